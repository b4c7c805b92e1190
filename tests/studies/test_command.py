"""The generated commands check a value once, in the config: for every whole-number option
of the commands generated from a config (studies/command.py), the command line accepts a value
exactly when the config does, and a refusal names the option typed (the CLI) where the config
names its field (the Python API). The values tried straddle every bound the configs have."""
from __future__ import annotations

import dataclasses
import importlib

import pytest

from studies import cli
from studies.command import Option
from studies.validate import UsageError

GENERATED = [name for name, (module, _) in cli.SUBCOMMANDS.items()
             if hasattr(importlib.import_module(module), "COMMAND")]
#: around every count bound of the five configs: 0, 1, 2, 5, 8, 64, 100, 200, 1000, 3600, 10**5, 2**32
VALUES = (-1, 0, 1, 2, 3, 4, 5, 7, 8, 63, 64, 65, 100, 101, 199, 200, 201, 1000, 1001, 3600, 3601, 100_000,
          100_001, 200_000, 200_001, 2**32 - 1, 2**32)


def _whole_number_options(command):
    """(field name, option) of each option that sets one field to the whole number typed."""
    return [(f.name, o) for f in dataclasses.fields(command.config) for o in f.metadata.get("cli", ())
            if isinstance(o, Option) and o.type is int and o.parse is None and not o.fields]


def _cases():
    for name in GENERATED:
        command = importlib.import_module(cli.SUBCOMMANDS[name][0]).COMMAND
        for field, option in _whole_number_options(command):
            yield pytest.param(name, command, field, option, id=f"{name}{option.flag}")


def test_the_five_study_commands_are_generated():
    assert {"compare", "robustness", "tolerance", "tradeoff", "classical"} <= set(GENERATED)


@pytest.mark.parametrize("name, command, field, option", list(_cases()))
def test_the_command_line_and_the_config_agree_on_every_value(name, command, field, option):
    parser = cli.build_parser(name)
    refused_somewhere = accepted_somewhere = False
    for value in VALUES:
        try:
            command.config(**{field: value})
            api = None
        except ValueError as exc:
            api = str(exc)
        args = parser.parse_args([name, option.flag, str(value)])
        try:
            command.config_from_args(args)
            line = None
        except UsageError as exc:
            line = str(exc)
        assert (api is None) == (line is None), (value, api, line)
        if api is not None:
            refused_somewhere = True
            assert field in api and option.flag not in api, api  # the API names the field
            assert line.startswith(f"{option.flag} = {value}: "), line  # the command line, the option typed
        else:
            accepted_somewhere = True
    assert refused_somewhere and accepted_somewhere  # the values straddle a bound of this option


@pytest.mark.parametrize("package, name", [("studies.compare", "compare"), ("studies.classical", "classical")])
def test_python_m_a_study_package_is_its_subcommand(package, name, monkeypatch, capsys):
    """``python -m studies.compare ARGS`` runs ``ankle-design compare ARGS``: its arguments
    reach the subcommand, whose exit code it is."""
    import runpy

    monkeypatch.setattr("sys.argv", [package, "--points", "1", "--out", "never-written"])
    with pytest.raises(SystemExit) as stop:
        runpy.run_module(package, run_name="__main__")
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ankle-design {name}: error: --points = 1: expected a whole number in "), err
