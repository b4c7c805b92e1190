"""The main job's benchmark (benchmarks/bench_reproduce.py) times what its rows name: the
program it runs for a row with no setup and with one, and the settings it reads back from a
finished job (a growth row whose setting did not take effect is refused, not published)."""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

# the repository's benchmarks/, however deep in tests/ this file sits
BENCHMARKS = next(p / "benchmarks" for p in Path(__file__).resolve().parents if (p / "benchmarks").is_dir())


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCHMARKS))  # the benchmark imports its siblings (bench_nlp) by name
    try:
        spec = importlib.util.spec_from_file_location("bench_reproduce", BENCHMARKS / "bench_reproduce.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.path.remove(str(BENCHMARKS))


@pytest.mark.parametrize("setup", ["", "  ", "import math; math.tau = 7"])
def test_the_job_s_program_runs_its_setup_first_and_is_python_with_or_without_one(bench, tmp_path, setup):
    code = bench.job_code(tmp_path / "out", ("--quick",), setup)
    compile(code, "<job>", "exec")  # an empty setup used to leave "import sys; ; from ..." behind
    # run with studies.cli replaced by a stub that prints what reproduce would get
    stub = tmp_path / "stub" / "studies"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("")
    (stub / "cli.py").write_text("import math\ndef main(argv):\n    print(repr(argv), math.tau)\n    return 0\n")
    done = subprocess.run([sys.executable, "-c", code], env={"PYTHONPATH": str(stub.parent)}, cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)  # cwd: not the tree's own studies/
    assert done.returncode == 0, done.stderr
    argv, tau = done.stdout.rsplit(" ", 1)
    assert eval(argv) == ["reproduce", "--out", str(tmp_path / "out"), "--no-progress", "--quick"]
    assert float(tau) == (7.0 if setup.strip() else pytest.approx(6.283185307179586))


def _finished_job(root: Path, points: int, people: int | None, de_seeds: dict) -> Path:
    (root / "tables").mkdir(parents=True)
    (root / "summary.json").write_text(json.dumps({"config": {"points": points}}))
    if people is not None:
        (root / "tables" / "accommodation_shares.tex").write_text(f"Who the device fits among {people} adults")
    records = root / "data" / "nlp_vs_de" / "records"
    records.mkdir(parents=True)
    for objective, k in de_seeds.items():
        for seed in range(k):
            (records / f"{objective}-de-seed{seed}.json").write_text("{}")
    for seed in range(10):  # the NLP's and the paper's DE readings: on every seed, not DE (ours)
        for name in ("compact-ipopt", "paper-de-paper-printed", "paper-de-paper-intended"):
            (records / f"{name}-seed{seed}.json").write_text("{}")
    return root


def test_the_settings_a_job_ran_with_are_read_from_its_outputs(bench, tmp_path):
    got = bench.settings_run(_finished_job(tmp_path / "a", 720, 20_000, {"compact": 3, "torque": 3, "paper": 3}))
    assert got == {"points": 720, "people": 20_000, "de_seeds": 3}
    got = bench.settings_run(_finished_job(tmp_path / "c", 360, 1000, {"compact": 3, "paper": 2}))
    assert got["de_seeds"] == {"compact": 3, "paper": 2}  # DE (ours) on the paper objective counts
    got = bench.settings_run(_finished_job(tmp_path / "b", 360, None, {}))
    assert got == {"points": 360, "people": None, "de_seeds": None}
    assert [e for _, _, _, e in bench.GROWTH][0] == bench.DEFAULTS
    assert {e["people"] for _, _, _, e in bench.GROWTH} == {20_000, 50_000, 100_000}


def test_a_tree_s_job_runs_that_tree_s_code_from_anywhere(bench, tmp_path, monkeypatch):
    """``--code NAME=TREE``: the job runs TREE's code even when started from another source
    tree (``python -c`` puts the working directory first on sys.path)."""
    stub = tmp_path / "tree" / "studies"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("")
    (stub / "cli.py").write_text(
        "import json, pathlib, sys\n"
        "def main(argv):\n"
        "    out = pathlib.Path(argv[argv.index('--out') + 1]); out.mkdir(parents=True)\n"
        "    (out / 'summary.json').write_text(json.dumps({'config': {'points': 360}, 'wall_time_s': 0.1,\n"
        "        'sections': {'the stub tree': {'wall_time_s': 0.1}}}))\n"
        "    print('Elapsed (wall clock) time (h:mm:ss or m:ss): 0:00.10\\nUser time (seconds): 0.05\\n'\n"
        "          'System time (seconds): 0.01\\nMaximum resident set size (kbytes): 1024', file=sys.stderr)\n"
        "    return 0\n")
    monkeypatch.setattr(bench, "job_command", lambda code: [sys.executable, "-c", code])
    monkeypatch.chdir(bench.REPO)  # a source tree with its own studies/
    row = bench.run_job(tmp_path / "tree", timeout_s=60)
    assert row["sections"] == {"the stub tree": 0.1} and row["peak_rss_mb"] == 1.0


def test_a_run_s_tables_are_checked_against_the_goldens_cell_by_cell(bench, tmp_path):
    """``tables_differing``: [] when every table is its golden, the name of one whose cell
    changed, of one missing and of one extra; None without goldens (nothing to check)."""
    sys.path.insert(0, str(BENCHMARKS.parent / "tests"))
    try:
        from table_cells import golden_of
    finally:
        sys.path.remove(str(BENCHMARKS.parent / "tests"))
    from studies.reporting.latex import write_table

    out, golden = tmp_path / "out", tmp_path / "golden"
    (out / "tables").mkdir(parents=True)
    golden.mkdir()
    for name, value in (("alpha", 1.25), ("beta", 2.5)):
        path = write_table([{"x": value}], [("x", "X")], out / "tables" / f"{name}.tex", "A caption.", f"tab:{name}")
        (golden / f"{name}.tsv").write_text(golden_of(path), encoding="utf-8")
    assert bench.tables_differing(out, golden) == []
    write_table([{"x": 1.26}], [("x", "X")], out / "tables" / "alpha.tex", "A caption.", "tab:alpha")
    assert bench.tables_differing(out, golden) == ["alpha"]
    (out / "tables" / "beta.tex").rename(out / "tables" / "gamma.tex")
    assert bench.tables_differing(out, golden) == ["alpha", "beta", "gamma"]
    assert bench.tables_differing(out, tmp_path / "none") is None
