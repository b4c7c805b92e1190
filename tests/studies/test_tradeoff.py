"""`ankle-design tradeoff`: the epsilon-constraint front against independent references.

* Every front point is feasible by tests/independent.py's own closed forms and grid, its
  objectives recomputed apart from the tool (the sum of the lengths, the closed-form
  transmission extremes, the loop-closure velocity ratio's difference), and it meets its
  limit on B.
* The front is monotone (B up, A down), both ends are the objectives' own optima.
* No other design beats a front point at its limit: cold IPOPT solves from many generated
  starts (another solver, other starts), and a dense scan of the designs of the 80 deg
  swing (crank x rocker, the coupler from the exact swing).
* The dominance filter and the knee on made-up points, each side of the tolerance.
* A run killed with SIGKILL part way and run again ends with the uninterrupted records.
* Bad input: exit 2, one line, nothing written; no verified anchor: exit 1 and says why.
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import independent
from kill_run import kill_after
from formulation.design import Design
from linkage_scan import coupler_roots, motion_peak
from solvers.multistart import best_of_starts
from solvers.registry import build_solver
from studies.cli import main
from studies.engine import comparable
from studies.tradeoff import TradeoffConfig, epsilon_grid, run_study
from studies.tradeoff.front import DOMINANCE_RTOL, dominates, is_monotone, knee, nondominated
from studies.tradeoff.outputs import summarise, write_outputs

GRID = 72  # the transmission angle's extremes lie at theta2 = 0 and 180 deg, grid angles of 72


def independent_value(objective, lengths_mm):
    r = np.asarray(lengths_mm) / 1000.0
    if objective == "compact":
        return float(np.sum(lengths_mm))
    if objective == "transmission":
        lo, hi = independent.transmission_extremes_rad(*r)
        return math.degrees(max(abs(lo - math.pi / 2), abs(hi - math.pi / 2)))
    return motion_peak(objective, lengths_mm)


@pytest.fixture(scope="module")
def compact_front(tmp_path_factory):
    config = TradeoffConfig(objectives=("transmission", "compact"), points=9, grid_points=GRID, chains=2, jobs=1)
    run = run_study(config, tmp_path_factory.mktemp("front"))
    return config, summarise(run, config)


@pytest.fixture(scope="module")
def smooth_front(tmp_path_factory):
    config = TradeoffConfig(objectives=("transmission", "smoothness"), points=7, grid_points=360, chains=1, jobs=1)
    run = run_study(config, tmp_path_factory.mktemp("smooth"))
    return config, summarise(run, config)


@pytest.mark.parametrize("which", ["compact_front", "smooth_front"])
def test_every_front_point_is_feasible_and_meets_its_limit_by_independent_numbers(which, request):
    config, summary = request.getfixturevalue(which)
    a, b = config.objectives
    front = summary["front"]
    assert len(front) == config.points and not summary["failed"]
    for p in front:
        assert p["verified"]
        worst, where = independent.worst(p["lengths_mm"], config.problem(a))
        assert worst <= 1e-4, (p["index"], where)
        for name in (a, b):
            assert p["objectives"][name] == pytest.approx(independent_value(name, p["lengths_mm"]), abs=1e-5)
        if p["source"] == "epsilon":
            assert independent_value(b, p["lengths_mm"]) <= p["epsilon"] + 1e-4
    assert is_monotone(front, (a, b))
    assert front[0]["source"] == f"{b} optimum" and front[-1]["source"] == f"{a} optimum"
    # the interior limits are the even grid between the two ends, and each binds
    eps = epsilon_grid(front[0]["objectives"][b], front[-1]["objectives"][b], config.points)
    assert [p["epsilon"] for p in front[1:-1]] == pytest.approx(eps[1:-1], abs=1e-12)
    for p in front[1:-1]:
        assert any(n.startswith("objective_limit") for n in p["active"])
        assert p["objectives"][b] == pytest.approx(p["epsilon"], rel=1e-4)


def test_cold_solves_from_many_starts_do_not_beat_a_front_point(compact_front):
    config, summary = compact_front
    a, b = config.objectives
    for p in summary["front"][2:-1:2]:
        problem = config.problem(a, p["epsilon"])
        cold = best_of_starts(build_solver("ipopt", problem), problem, Design(), seed=7, n_starts=12)
        assert cold.success
        assert cold.fun >= p["objectives"][a] - 1e-6 * abs(p["objectives"][a])


def test_a_dense_scan_does_not_beat_a_front_point_at_its_limit(compact_front):
    config, summary = compact_front
    p = summary["front"][len(summary["front"]) // 2]
    eps = p["epsilon"]
    best = math.inf
    # the front's points have the crank at its 100 mm bound: the scan is fine around there
    for r2 in (100.0, 100.5, 101.0, 102.0):
        for r4 in np.arange(150.0, 165.01, 0.1):
            for r3 in coupler_roots(0.28, r2 / 1000, r4 / 1000, math.radians(80), 0.2, 0.3, samples=101):
                lengths = (280.0, r2, 1000 * r3, r4)
                if sum(lengths) <= eps:
                    lo, hi = independent.transmission_extremes_rad(0.28, r2 / 1000, r3, r4 / 1000)
                    if math.radians(30) <= lo and hi <= math.radians(150):
                        best = min(best, independent_value("transmission", lengths))
    assert math.isfinite(best)  # the scan found designs within the limit
    assert best >= p["objectives"]["transmission"] - 1e-6
    assert best <= p["objectives"]["transmission"] + 0.3  # and comes within the scan's step of it


def _point(index, a, b):
    return {"index": index, "objectives": {"A": a, "B": b}}


def test_dominated_points_are_removed_on_each_side_of_the_tolerance():
    names = ("A", "B")
    tiny = 0.1 * DOMINANCE_RTOL
    points = [_point(0, 3.0, 1.0), _point(1, 2.0, 2.0), _point(2, 2.5, 2.5),  # 2 is dominated by 1
              _point(3, 1.0, 3.0), _point(4, 1.0 + tiny, 3.0 + tiny)]  # 4 is 3 within the tolerance: a twin
    front, dropped = nondominated(points, names)
    assert [p["index"] for p in front] == [0, 1, 3]
    assert [p["index"] for p in dropped] == [2, 4]
    # just past the tolerance the near twin is dominated
    worse = _point(5, 1.0 + 10 * DOMINANCE_RTOL, 3.0)
    assert dominates(points[3], worse, names) and not dominates(points[3], points[4], names)
    assert is_monotone([points[0], points[1], points[3]], names)
    assert not is_monotone([points[0], points[2], points[1]], names)


def test_the_knee_is_the_corner_of_an_l_shaped_front_and_none_on_a_line():
    names = ("A", "B")
    corner = [_point(0, 10.0, 0.0), _point(1, 1.0, 1.0), _point(2, 0.5, 5.0), _point(3, 0.0, 10.0)]
    assert knee(corner, names) == (1, pytest.approx(1.0 - 0.1 - 0.1))
    line = [_point(k, 10.0 - k, float(k)) for k in range(5)]
    assert knee(line, names) == (None, 0.0)
    assert knee(corner[:2], names) == (None, 0.0)


def test_the_paper_device_is_placed_against_the_front(compact_front):
    config, summary = compact_front
    ref = summary["reference"]
    assert ref["lengths_mm"] == [280.0, 104.0, 235.0, 164.0]
    assert not ref["feasible"] and ref["worst_group"] == "rocker_range"  # its swing is 79.69 deg, not 80
    assert ref["objectives"]["compact"] == pytest.approx(783.0)
    # at its own 783 mm the front's best transmission is better, found by its own solve
    assert ref["front_a_at_its_b"] < ref["objectives"]["transmission"]
    assert ref["gap_a"] == pytest.approx(ref["objectives"]["transmission"] - ref["front_a_at_its_b"])
    assert independent_value("compact", ref["front_point_lengths_mm"]) <= 783.0 + 1e-4
    assert ref["dominated_by_front"]


def test_outputs_list_every_point_with_its_lengths_active_rows_and_verified(compact_front, tmp_path):
    config, summary = compact_front
    doc = write_outputs(summary, config, tmp_path)
    on_disk = json.loads((tmp_path / "tradeoff.json").read_text())
    assert on_disk["front"] == json.loads(json.dumps(doc["front"]))
    for p in on_disk["front"]:
        assert set(p) >= {"objectives", "lengths_mm", "active", "verified"}
    csv = (tmp_path / "front.csv").read_text().splitlines()
    assert len(csv) == 1 + len(summary["front"]) and csv[0].startswith("index,source,epsilon")
    tex = (tmp_path / "tradeoff.tex").read_text()
    assert "knee" in tex and "\\label{tab:tradeoff}" in tex
    assert (tmp_path / "front.pdf").stat().st_size > 0 and (tmp_path / "front.png").stat().st_size > 0


def test_two_objectives_without_a_conflict_give_one_point(tmp_path):
    config = TradeoffConfig(objectives=("speed", "smoothness"), points=5, grid_points=GRID, jobs=1,
                            reference_mm=None)
    summary = summarise(run_study(config, tmp_path), config)
    assert len(summary["front"]) == 1
    assert any("no trade-off" in f for f in summary["findings"])


def _command(out, *extra):
    return [sys.executable, "-m", "studies.cli", "tradeoff", "--objectives", "transmission", "compact",
            "--grid-points", str(GRID), "--out", str(out), "--jobs", "1", "--no-progress", "--json", *extra]


def _records(out):
    return {p.name: comparable(json.loads(p.read_text())) for p in (out / "records").glob("*.json")}


def test_sigkill_part_way_then_the_same_command_ends_with_the_uninterrupted_records(tmp_path):
    extra = ("--points", "62", "--chains", "30", "--starts", "2")
    whole = tmp_path / "whole"
    done = subprocess.run(_command(whole, *extra), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    killed = tmp_path / "killed"
    records = killed / "records"

    def chains_written():
        return [p for p in records.glob("chain-*.json")] if records.is_dir() else []

    kill_after(_command(killed, *extra), chains_written, 3, deadline_s=300)
    assert len(chains_written()) < 30 and not (killed / "tradeoff.json").exists()
    rerun = subprocess.run(_command(killed, *extra), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    doc = json.loads(rerun.stdout)
    assert doc["cases_reused"] >= 2 + 3  # both anchors and the chains finished before the kill
    assert _records(killed) == _records(whole)
    assert comparable(doc["front"]) == comparable(json.loads((whole / "tradeoff.json").read_text())["front"])
    assert not [p for p in killed.rglob(".*") if p.is_file()]  # no temporary file left


@pytest.mark.parametrize("argv, words", [
    (["--objectives", "compact", "compact"], "two different objectives"),
    (["--points", "1"], "--points = 1"),
    (["--ground-mm", "wide"], "--ground-mm"),
    (["--ground-mm", "50"], "ground_mm"),
    (["--reference-mm", "280", "104", "235"], "--reference-mm"),
    (["--chains", "0"], "--chains = 0"),
    (["--grid-points", "4"], "--grid-points = 4"),
])
def test_bad_input_exits_2_in_one_line_and_writes_nothing(argv, words, tmp_path, capsys):
    out = tmp_path / "o"
    code = main(["tradeoff", "--out", str(out), *argv])
    stdout, err = capsys.readouterr()
    assert code == 2 and stdout == "" and err.count("\n") == 1 and words in err
    assert not out.exists()


def test_no_verified_anchor_means_no_front_and_exit_1(tmp_path, capsys):
    code = main(["tradeoff", "--out", str(tmp_path), "--target-range-deg", "175", "--grid-points", str(GRID),
                 "--starts", "2", "--jobs", "1", "--no-progress", "--json"])
    doc = json.loads(capsys.readouterr()[0])
    assert code == 1
    assert doc["front"] == [] and "no front" in doc["findings"][0]


def test_the_records_are_the_same_in_this_process_and_on_a_pool(tmp_path):
    config = TradeoffConfig(objectives=("transmission", "compact"), points=6, grid_points=GRID, chains=2,
                            starts=2, jobs=1)
    run_study(config, tmp_path / "here")
    run_study(TradeoffConfig(**{**config.__dict__, "jobs": 2}), tmp_path / "pool")
    here, pool = _records(tmp_path / "here"), _records(tmp_path / "pool")
    assert {n.removesuffix(".json") for n in here} == {"anchor-transmission", "anchor-compact", "chain-000",
                                                     "chain-001", "reference"}
    strip = lambda r: {k: v for k, v in r.items() if k not in ("config", "worker")}  # noqa: E731
    assert {k: strip(v) for k, v in here.items()} == {k: strip(v) for k, v in pool.items()}
