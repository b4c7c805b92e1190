"""`compare --config`: CompareConfig keys and a [design] table, command-line options on top."""
import pytest

from studies.cli import build_parser, main
from studies.compare import CompareConfig
from studies.compare.cli import COMMAND


def _settings(argv):
    return COMMAND.config_from_args(build_parser().parse_args(["compare", *argv]))


def test_defaults_without_a_file():
    assert _settings([]) == CompareConfig()


def test_file_then_command_line(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('seeds = [3, 4]\npoints = 90\nground_mm = 250.0\n[design.load]\nforce_n = 100.0\n')
    config = _settings(["--config", str(f)])
    assert (config.seeds, config.points, config.ground_mm, config.design.load.force_n) == ((3, 4), 90, 250.0, 100.0)
    config = _settings(["--config", str(f), "--seeds", "2", "--ground-mm", "free"])
    assert (config.seeds, config.points, config.ground_mm) == ((0, 1), 90, None)


@pytest.mark.parametrize("text, key", [("sedes = [1]\n", "sedes"), ("points = 3\n", "points"),
                                       ("[design.load]\nforce_n = -1.0\n", "design.load.force_n")])
def test_bad_file_exits_2_naming_the_key(tmp_path, capsys, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["compare", "--config", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err and err.count("\n") == 1


def test_bad_ground_option_names_it(capsys):
    assert main(["compare", "--ground-mm", "abc"]) == 2
    assert "--ground-mm" in capsys.readouterr().err
