"""The generated commands check a value once, in the config: for every whole-number and
real-number option of the commands generated from a config (studies/command.py), a nested
config's included, the command line accepts a value exactly when the config does, and a
refusal names the option typed (the CLI) where the config names its field (the Python API).
The values tried straddle every bound the configs have. And the generator's own features:
options of a group exclude each other, a nested config's options set its fields."""
from __future__ import annotations

import argparse
import dataclasses
import importlib
from dataclasses import dataclass, field

import pytest

from studies import cli
from studies.command import Command, Option, cli as cli_options, field_options, nested
from studies.validate import UsageError, finite_float

GENERATED = [name for name, (module, _) in cli.SUBCOMMANDS.items()
             if hasattr(importlib.import_module(module), "COMMAND")]
#: around every count bound of the configs: 0, 1, 2, 5, 8, 10, 64, 100, 200, 1000, 3600, 10**5, 10**6, 10**7, 2**32
WHOLE = (-1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 63, 64, 65, 100, 101, 199, 200, 201, 1000, 1001, 3600, 3601,
         100_000, 100_001, 200_000, 200_001, 1_000_000, 1_000_001, 10_000_000, 10_000_001, 2**32 - 1, 2**32)
#: around every bound of the real-number options: 0, 0.01, 0.9, 1, 5, 20, 90, 100, 180, 360, 2000, 10**4
REAL = (-1e308, -361.0, -360.0, -1.0, -0.95, -0.9, -0.5, 0.0, 0.005, 0.01, 0.5, 0.9, 0.95, 1.0, 1.5, 4.0, 5.0,
        5.5, 10.0, 20.0, 20.5, 89.0, 90.0, 91.0, 100.0, 100.5, 179.0, 180.0, 360.0, 361.0, 1999.0, 2000.0, 2001.0,
        10_000.0, 10_001.0, 1e308)
#: the options each command needs on every line (accommodation's and build's --out is required; it is never
#: written: the test checks the config, not the run)
REQUIRED = {"accommodation": ["--out", "never-written"], "build": ["--out", "never-written"]}


def _number_options(command):
    """(config type, field name, option, values) of each option that sets one field of the
    command's config, or of a config nested in it, to the one number typed."""
    found = []
    for option, f, path in field_options(command.config):
        if not isinstance(option, Option) or option.parse is not None or option.fields or option.nargs:
            continue
        owner = command.config
        for name in path:
            owner = type(next(g for g in dataclasses.fields(owner) if g.name == name).default_factory())
        if option.type is int:
            found.append((owner, f.name, option, WHOLE))
        elif option.type is finite_float:
            found.append((owner, f.name, option, REAL))
    return found


def _cases():
    for name in GENERATED:
        command = importlib.import_module(cli.SUBCOMMANDS[name][0]).COMMAND
        for owner, field_name, option, values in _number_options(command):
            yield pytest.param(name, command, owner, field_name, option, values, id=f"{name}{option.flag}")


def test_the_study_commands_are_generated():
    assert {"compare", "robustness", "tolerance", "tradeoff", "classical", "accommodation", "build"} <= set(GENERATED)


def test_the_moved_commands_whole_and_real_number_options_are_all_tried():
    tried = {p.id for p in _cases()}
    assert {"accommodation--people", "accommodation--uncertainty-draws", "accommodation--optimize-settings",
            "accommodation--use-fraction", "accommodation--min-hole-spacing-mm", "accommodation--end-margin-deg",
            "accommodation--pd-correlation", "accommodation--strength-fraction",
            "accommodation--candidate-step-deg", "build--points", "build--load",
            "build--load-arm", "build--load-direction", "build--allowed-deg", "build--crank-deg",
            "build--chain-centre-mm", "build--handle-deg", "build--handle-arm-mm", "patients--height-m",
            "patients--mass-kg", "patients--plantar-deg", "patients--dorsi-deg", "patients--strength-fraction",
            "patients--arm-torque-nm", "patients--strap-preload-n", "patients--safety-fraction", "patients--points",
            "patients--grid", "patients--block-size"} <= tried


@pytest.mark.parametrize("name, command, owner, field, option, values", list(_cases()))
def test_the_command_line_and_the_config_agree_on_every_value(name, command, owner, field, option, values):
    parser = cli.build_parser(name)
    refused_somewhere = accepted_somewhere = False
    for value in values:
        try:
            owner(**{field: value})
            api = None
        except ValueError as exc:
            api = str(exc)
        typed = repr(value) if isinstance(value, float) else str(value)
        args = parser.parse_args([name, *REQUIRED.get(name, []), f"{option.flag}={typed}"])
        try:
            command.config_from_args(args)
            line = None
        except UsageError as exc:
            line = str(exc)
        assert (api is None) == (line is None), (value, api, line)
        if api is not None:
            refused_somewhere = True
            assert field in api and option.flag not in api, api  # the API names the field
            # the command line: the option and the value typed ("--ground-mm: ProblemConfig.ground_mm = ..."
            # where a config the value is passed on to refused it)
            assert line.startswith(f"{option.flag} = {typed}") or (line.startswith(f"{option.flag}: ")
                                                                  and f" = {typed}" in line), line
        else:
            accepted_somewhere = True
    assert refused_somewhere and accepted_somewhere  # the values straddle a bound of this option


@dataclass(frozen=True)
class _Inner:
    draws: int = field(default=5, metadata=cli_options(Option("--draws", "draws (default: {default})", type=int)))

    def __post_init__(self):
        if not 1 <= self.draws <= 9:
            raise ValueError(f"draws = {self.draws!r}: expected a whole number in 1..9")


@dataclass(frozen=True)
class _Outer:
    fraction: float = field(default=1.0, metadata=cli_options(Option(
        "--fraction", "f (default: {default})", type=finite_float, group="strength")))
    stage: str | None = field(default=None, metadata=cli_options(Option(
        "--stage", "s", choices=("early", "late"), group="strength")))
    inner: _Inner = field(default_factory=_Inner, metadata=nested())
    seed: int = field(default=0, metadata=cli_options(Option("--seed", "seed (default: {default})", type=int)))

    def __post_init__(self):
        if not isinstance(self.inner, _Inner):
            raise ValueError(f"inner = {self.inner!r}: expected an _Inner")


def _parsed(*argv):
    command = Command(_Outer, progress=False)
    parser = argparse.ArgumentParser(prog="t", exit_on_error=False)
    command.add_arguments(parser)
    return command, parser, parser.parse_args(list(argv))


def test_options_of_one_group_exclude_each_other_and_each_alone_is_taken():
    command, parser, args = _parsed("--stage", "late")
    assert command.config_from_args(args) == _Outer(stage="late")
    assert command.config_from_args(_parsed("--fraction", "0.5")[2]) == _Outer(fraction=0.5)
    with pytest.raises(argparse.ArgumentError, match="not allowed with argument"):
        parser.parse_args(["--stage", "late", "--fraction", "0.5"])
    assert "[--fraction FRACTION | --stage {early,late}]" in " ".join(parser.format_usage().split())


def test_a_nested_config_s_option_sets_its_field_and_its_refusal_names_the_option():
    command, _, args = _parsed("--draws", "7", "--seed", "3")
    assert command.config_from_args(args) == _Outer(inner=_Inner(draws=7), seed=3)
    assert command.config_from_args(_parsed()[2]) == _Outer()
    with pytest.raises(UsageError) as refused:
        command.config_from_args(_parsed("--draws", "10")[2])
    assert str(refused.value) == "--draws = 10: expected a whole number in 1..9"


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


@dataclass(frozen=True)
class _Pair:
    low: float = field(default=1.0, metadata=cli_options(Option(
        "--both", "low and high from one text, LO:HI", parse=lambda text, current: dict(
            zip(("low", "high"), map(float, text.split(":")))))))
    high: float = field(default=2.0, metadata=cli_options(Option("--high", "high alone", type=finite_float)))


def test_a_parse_may_set_several_fields_and_a_later_option_wins():
    command = Command(_Pair, progress=False)
    parser = argparse.ArgumentParser(prog="t")
    command.add_arguments(parser)
    assert command.config_from_args(parser.parse_args(["--both", "3:4"])) == _Pair(low=3.0, high=4.0)
    assert command.config_from_args(parser.parse_args(["--both", "3:4", "--high", "5"])) == _Pair(low=3.0, high=5.0)


def test_a_command_s_own_check_runs_before_the_output_directory_is_made(tmp_path):
    def refuse_high(config, args):
        if config.high > 10:
            raise UsageError(f"--high = {config.high:g}: too high for this study")
        return "checked"

    command = Command(_Pair, progress=False, check=refuse_high)
    parser = argparse.ArgumentParser(prog="t")
    command.add_arguments(parser)
    out = tmp_path / "out"
    assert command.prepare(parser.parse_args(["--out", str(out)])) == (_Pair(), "checked")
    assert out.is_dir()
    out.rmdir()
    with pytest.raises(UsageError, match="too high"):
        command.prepare(parser.parse_args(["--high", "11", "--out", str(out)]))
    assert not out.exists()


@dataclass(frozen=True)
class _Titled:
    people: int = field(default=3, metadata=cli_options(Option("--people", "people", type=int, section="who")))
    early: bool = field(default=False, metadata=cli_options(Option(
        "--early", "early", const=True, group="stage", section="when")))
    late: bool = field(default=False, metadata=cli_options(Option(
        "--late", "late", const=True, group="stage", section="when")))
    jobs: int | None = None
    scheduler: str | None = None


def test_options_are_listed_under_their_section_s_title_and_a_group_excludes_within_it():
    """A field's Option.section and Command.sections (for the generated --out, --jobs,
    --no-progress) put each option under its titled argument group, in the order given; a
    mutually exclusive group sits inside its section."""
    command = Command(_Titled, sections={"--out": "who", "--jobs": "when", "--no-progress": "when"},
                      order=("--people", "--out", "--early", "--late", "--jobs", "--no-progress"))
    parser = argparse.ArgumentParser(prog="t", exit_on_error=False)
    command.add_arguments(parser)
    titles = {g.title: [a.option_strings[0] for a in g._group_actions] for g in parser._action_groups}
    assert titles["who"] == ["--people", "--out"]
    assert titles["when"] == ["--early", "--late", "--jobs", "--scheduler", "--scheduler-timeout", "--no-progress"]
    assert [a.option_strings[0] for a in parser._actions if a.option_strings] == [
        "-h", "--people", "--out", "--early", "--late", "--jobs", "--scheduler", "--scheduler-timeout",
        "--no-progress"]
    help_text = parser.format_help()
    assert help_text.index("who:") < help_text.index("  --people") < help_text.index("when:") < help_text.index(
        "  --early")
    assert command.config_from_args(parser.parse_args(["--late", "--people", "4"])) == _Titled(people=4, late=True)
    with pytest.raises(argparse.ArgumentError, match="not allowed with argument"):
        parser.parse_args(["--early", "--late"])
