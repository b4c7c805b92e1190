"""A study of another package, in one file, is a subcommand of ``ankle-design``: its config
dataclass (fields with their options), plan, solve_case, aggregate and write_outputs, and one
``COMMAND`` line. It is found through the entry-point group ``ankle_design.studies`` (a
``*.dist-info/entry_points.txt`` beside the file, as pip would write it) and run by
``python -m studies.cli`` in a real subprocess: the help shows its options, a good run exits 0
with its outputs and records and resumes on a rerun, a bad value exits 2 naming the option,
a failing case exits 1. Each run is a fresh interpreter (about 1 s): the point is the command
line a user runs, discovery included, not a call inside this process.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

STUDY = '''
"""Squares: case i computes i * i; the outputs hold their sum."""
import json
from dataclasses import dataclass, field
from pathlib import Path

from studies import engine
from studies.command import Command, Option, cli


@dataclass(frozen=True)
class SquaresConfig(engine.RunsOnExecutor):
    count: int = field(default=3, metadata=cli(Option("--count", "cases, 1..1000 (default: {default})",
                                                      metavar="K", type=int)))
    fail_at: int | None = field(default=None, metadata=cli(Option("--fail-at", "the case that raises",
                                                                  metavar="I", type=int)))
    jobs: int | None = None
    scheduler: str | None = None

    def __post_init__(self):
        if isinstance(self.count, bool) or not isinstance(self.count, int) or not 1 <= self.count <= 1000:
            raise ValueError(f"SquaresConfig.count = {self.count!r}: expected a whole number in 1..1000")
        self.executor  # validates jobs and scheduler


@dataclass(frozen=True)
class Case:
    index: int

    @property
    def name(self):
        return f"square-{self.index:04d}"


def plan(config):
    return [Case(i) for i in range(config.count)]


def settings_key(config):
    return "squares-v1"


def solve_case(case, config, cache):
    if case.index == config.fail_at:
        raise RuntimeError(f"case {case.index} fails on purpose")
    return {"square": case.index * case.index}


def aggregate(records, config):
    return {"total": sum(r["result"]["square"] for r in records if r["status"] == "ok")}


def write_outputs(summary, config, out_dir):
    (Path(out_dir) / "squares.json").write_text(json.dumps(summary))


COMMAND = Command(SquaresConfig, study=__name__, out="results/squares", help="the squares of 0..K-1 and their sum")
'''

ENTRY_POINTS = "[ankle_design.studies]\nsquares = squares_study:COMMAND\n"


@pytest.fixture
def plugin(tmp_path):
    """The study file and its distribution's metadata on a directory of their own."""
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "squares_study.py").write_text(textwrap.dedent(STUDY))
    info = lib / "squares_study-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: squares-study\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return lib


def _run(plugin: Path, *argv, cwd: Path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), str(ROOT)]), "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "studies.cli", *argv], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def test_a_study_in_one_file_is_a_command(plugin, tmp_path):
    listing = _run(plugin, "--help", cwd=tmp_path)
    assert listing.returncode == 0 and "the squares of 0..K-1 and their sum" in listing.stdout

    shown = _run(plugin, "squares", "--help", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    for words in ("--count K", "cases, 1..1000 (default: 3)", "--fail-at I", "--jobs JOBS", "--out DIR",
                  "(default: results/squares)", "--no-progress"):
        assert words in shown.stdout, words

    out = tmp_path / "out"
    first = _run(plugin, "squares", "--count", "5", "--jobs", "1", "--out", str(out), "--no-progress", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "5 cases (5 run, 0 reused)" in first.stdout
    n = 5
    assert json.loads((out / "squares.json").read_text()) == {"total": (n - 1) * n * (2 * n - 1) // 6}  # 30
    records = sorted(p.name for p in (out / "records").glob("*.json"))
    assert records == [f"square-{i:04d}.json" for i in range(n)]
    assert json.loads((out / "records" / "square-0004.json").read_text())["result"] == {"square": 16}

    again = _run(plugin, "squares", "--count", "5", "--jobs", "1", "--out", str(out), "--no-progress", cwd=tmp_path)
    assert again.returncode == 0 and "5 cases (0 run, 5 reused)" in again.stdout


def test_its_bad_value_exits_2_naming_the_option_and_a_failing_case_exits_1(plugin, tmp_path):
    refused = _run(plugin, "squares", "--count", "0", "--out", str(tmp_path / "never"), cwd=tmp_path)
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr == "ankle-design squares: error: --count = 0: expected a whole number in 1..1000\n"
    assert not (tmp_path / "never").exists()

    out = tmp_path / "out"
    failed = _run(plugin, "squares", "--count", "4", "--fail-at", "2", "--jobs", "1", "--out", str(out),
                  "--no-progress", cwd=tmp_path)
    assert failed.returncode == 1
    assert failed.stderr.startswith("ankle-design squares: error: 1 case raised (square-0002)")
    assert failed.stderr.count("\n") == 1 and "Traceback" not in failed.stderr
    record = json.loads((out / "records" / "square-0002.json").read_text())
    assert record["status"] == "error" and "fails on purpose" in record["error"]
    assert json.loads((out / "squares.json").read_text()) == {"total": 0 + 1 + 9}
