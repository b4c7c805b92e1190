"""The robustness study: the Wilson interval against hand values, the clustering of optima
on constructed designs, the start generators, rows that never offer an unverified design,
the CLI's JSON, and a real SIGKILL part-way whose resumed run gives the same summary as an
uninterrupted one."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from formulation.grashof import crank_rotation_margins
from formulation.problem import ProblemConfig
from formulation.paper_values import PAPER_LENGTHS_MM
from solvers.starts import generated_starts
from studies import cli, engine, robustness
from studies.robustness import outputs as robustness_outputs, summary as robustness_summary
from studies.robustness import RobustnessConfig, Variant
from studies.robustness.summary import cluster_optima
from studies.binomial import wilson_interval

Z = 1.959963984540054


# --- the Wilson interval ----------------------------------------------------------------------------

def test_wilson_interval_by_hand():
    # 0 of n: [0, z^2 / (n + z^2)]; n of n: [n / (n + z^2), 1] (the score interval's closed forms)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(Z**2 / (10 + Z**2), rel=1e-12)  # 0.27753
    lo, hi = wilson_interval(10, 10)
    assert lo == pytest.approx(10 / (10 + Z**2), rel=1e-12) and hi == 1.0  # 0.72247
    # 5 of 10: centre 1/2, half-width z sqrt(1/40 + z^2/400) / (1 + z^2/10) = 0.26340
    lo, hi = wilson_interval(5, 10)
    half = Z * math.sqrt(0.025 + Z**2 / 400) / (1 + Z**2 / 10)
    assert (lo, hi) == pytest.approx((0.5 - half, 0.5 + half), rel=1e-12)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)  # the textbook table value for 5/10
    # 1 of 1: [1 / (1 + z^2), 1] = [0.2065, 1]
    assert wilson_interval(1, 1)[0] == pytest.approx(1 / (1 + Z**2), rel=1e-12)
    assert wilson_interval(0, 0) is None


@pytest.mark.parametrize("n", [1, 3, 7, 10, 33, 100, 999])
def test_wilson_interval_ends_are_exact_at_none_and_all(n):
    assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0
    for k in range(0, n + 1, max(1, n // 7)):
        lo, hi = wilson_interval(k, n)
        assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_outputs_for_all_and_none_verified(tmp_path):
    """Every figure and table is drawn when a row is 10/10 or 0/10 (an interval end at
    exactly 1 or 0 once made a negative error bar)."""
    config = RobustnessConfig(objectives=("compact",), solvers=("ipopt", "de"))
    recs = [_record(f"a{i}", "ipopt", True, 772.9, [280, 100, 188.8, 204.6], 1e-9) for i in range(10)]
    recs += [_record(f"b{i}", "de", False, 700.0, [280, 90, 180, 200], 0.3, "maxiter") for i in range(10)]
    summary = robustness_outputs.write_outputs(robustness_summary.aggregate(recs, config), config, tmp_path,
                                               records=recs, dpi=40)
    assert [r["success_ci95"] for r in summary["rows"]] == [[wilson_interval(10, 10)[0], 1.0],
                                                              [0.0, wilson_interval(0, 10)[1]]]
    assert all((tmp_path / f).is_file() for f in summary["files"])


def test_wilson_interval_contains_the_rate_and_narrows_with_n():
    widths = []
    for n in (10, 100, 1000):
        lo, hi = wilson_interval(n // 2, n)
        assert lo < 0.5 < hi
        widths.append(hi - lo)
    assert widths[0] > widths[1] > widths[2]
    assert widths[2] == pytest.approx(2 * Z * math.sqrt(0.25 / 1000), rel=2e-3)  # the normal limit


# --- clustering ----------------------------------------------------------------------------------------

def test_cluster_optima_on_constructed_designs():
    a, b, c = np.array([280.0, 100, 190, 205]), np.array([280.0, 150, 200, 250]), np.array([280.0, 120, 260, 170])
    designs = [(a + [0, 0.3, 0, 0], 10.0002), (b, 12.0), (a, 10.0), (c, 15.0), (a + [0, 0, -0.4, 0.4], 10.0001),
               (b + [0, 0, 0.9, 0], 12.001), (c + [0, 2.0, 0, 0], 15.1)]
    optima = cluster_optima(designs, tol_mm=1.0)
    assert [o["count"] for o in optima] == [3, 2, 1, 1]  # c + 2 mm is a fourth optimum
    assert optima[0]["lengths_mm"] == a.tolist() and optima[0]["fun"] == 10.0  # the best represents
    assert optima[1]["lengths_mm"] == b.tolist()
    assert [o["fun"] for o in optima] == sorted(o["fun"] for o in optima)
    assert cluster_optima(list(reversed(designs)), tol_mm=1.0) == optima  # order of the records
    assert [o["count"] for o in cluster_optima(designs, tol_mm=3.0)] == [3, 2, 2]
    assert cluster_optima([], tol_mm=1.0) == []


def test_shape_clustering_merges_similar_linkages_only():
    base = np.array([280.0, 100, 190, 205])
    designs = [(base, 1.0), (base * 0.8, 1.0), (base * 1.07, 1.0), (base + [0, 5, 0, 0], 1.1)]
    assert [o["count"] for o in cluster_optima(designs, tol_mm=1.0, shape=True)] == [3, 1]
    assert len(cluster_optima(designs, tol_mm=1.0, shape=False)) == 4


# --- start generators -----------------------------------------------------------------------------------

@pytest.mark.parametrize("ground", [None, 280.0])
def test_start_generators(ground):
    config = ProblemConfig(ground_mm=ground)
    n = 64
    for kind in robustness.GENERATORS:
        x = generated_starts(kind, n, config, seed=3)
        assert x.shape == (n, 4) and np.all(x >= config.lower_mm) and np.all(x <= config.upper_mm)
        if ground is not None:
            assert np.all(x[:, 0] == ground)
        np.testing.assert_array_equal(x, generated_starts(kind, n, config, seed=3))  # seeded
        assert not np.array_equal(x, generated_starts(kind, n, config, seed=4))
        crank_rocker = np.all(np.stack(crank_rotation_margins(*x.T)) > config.grashof_margin_mm, axis=0)
        if kind in ("sobol", "uniform"):
            assert crank_rocker.all()
        elif kind == "non-crank-rocker":
            assert not crank_rocker.any()
    x = generated_starts("paper-perturbed", 4000, config, seed=0, perturbation_mm=10.0)
    free = slice(1, 4) if ground is not None else slice(0, 4)
    # clipping at 100 mm moves the crank's mean a little; the other links are far from the box
    np.testing.assert_allclose(x[:, 2:].mean(axis=0), PAPER_LENGTHS_MM[2:], atol=1.0)
    assert np.std(x[:, free][:, -1]) == pytest.approx(10.0, rel=0.05)


def test_generator_errors_name_the_value():
    with pytest.raises(ValueError, match=r"start generator = 'grid': expected one of"):
        generated_starts("grid", 4, ProblemConfig())
    with pytest.raises(ValueError, match="RobustnessConfig.generators"):
        RobustnessConfig(generators=("grid",))
    with pytest.raises(ValueError, match=r"RobustnessConfig.starts = 0: expected a whole number in 1\.\.100000"):
        RobustnessConfig(starts=0)
    with pytest.raises(ValueError, match="Variant.name"):
        Variant(name="a b/c")
    with pytest.raises(ValueError, match="names repeat"):
        RobustnessConfig(variants=(Variant(), Variant()))


# --- aggregation ----------------------------------------------------------------------------------------

def _record(name, solver, success, fun, x, violation, status="Solve_Succeeded", nit=10, wall=0.01):
    return {"name": name, "status": "ok",
            "case": {"objective": "compact", "solver": solver, "variant": "baseline", "generator": "sobol",
                     "index": 0, "seed": 0, "x0_mm": [280, 120, 200, 200]},
            "result": {"x": x, "fun": fun, "success": success, "max_violation": violation, "status": status,
                       "nit": nit, "wall_time_s": wall}}


def test_a_row_without_a_verified_design_offers_none():
    config = RobustnessConfig(objectives=("compact",), solvers=("ipopt", "de"))
    recs = [_record("a", "ipopt", False, 700.0, [280, 90, 180, 200], 0.3, "Infeasible_Problem_Detected"),
            _record("b", "ipopt", False, 710.0, [280, 95, 180, 200], 0.02, "Maximum_Iterations_Exceeded"),
            _record("c", "de", True, 772.9, [280, 100, 188.8, 204.6], 1e-9, "converged"),
            _record("d", "de", True, 773.0, [280, 100, 188.9, 204.6], 1e-9, "converged")]
    rows = {r["solver"]: r for r in robustness_summary.aggregate(recs, config)["rows"]}
    ip, de = rows["ipopt"], rows["de"]
    assert ip["verified"] == 0 and ip["best_fun"] is None and ip["best_lengths_mm"] is None and ip["optima"] == []
    assert ip["smallest_violation"] == 0.02 and ip["success_rate"] == 0.0
    assert ip["failure_status"] == {"Infeasible_Problem_Detected": 1, "Maximum_Iterations_Exceeded": 1}
    assert de["verified"] == 2 and de["best_fun"] == 772.9 and de["distinct_optima"] == 1
    assert de["optima"][0]["count"] == 2 and de["smallest_violation"] is None
    assert de["success_ci95"] == pytest.approx([2 / (2 + Z**2), 1.0])
    text = robustness_summary.findings(list(rows.values()), config)
    assert text[0].startswith("compact / ipopt / baseline / sobol: no verified design from 2 starts")
    assert "smallest violation 0.02" in text[0]


# --- the command line ---------------------------------------------------------------------------------

ARGS = ["robustness", "--objectives", "compact", "transmission", "--solvers", "ipopt", "ipopt-exchange",
        "--points", "36", "--no-progress", "--json"]


def test_cli_json_rows_and_the_same_rows_again(tmp_path, capsys):
    argv = [*ARGS, "--starts", "4", "--target-range-deg", "60", "80", "--jobs", "1"]
    assert cli.main([*argv, "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)
    assert len(first["rows"]) == 2 * 2 * 2 and first["wall_time_s"] > 0
    row = first["rows"][0]
    for key in ("objective", "solver", "variant", "starts", "verified", "success_rate", "success_ci95",
                "best_fun", "best_lengths_mm", "optima", "median_wall_time_s"):
        assert key in row
    assert {r["variant"] for r in first["rows"]} == {"target60", "target80"}
    for r in first["rows"]:
        assert r["starts"] == 4 and r["verified"] <= 4
        assert sum(o["count"] for o in r["optima"]) == r["verified"]
        if r["verified"]:
            assert r["best_fun"] == r["optima"][0]["fun"] and r["best_lengths_mm"] == r["optima"][0]["lengths_mm"]
    assert cli.main([*argv, "--out", str(tmp_path / "b")]) == 0
    again = json.loads(capsys.readouterr().out)
    assert strip_times(again["rows"]) == strip_times(first["rows"])
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert all((tmp_path / "a" / f).is_file() for f in summary["files"])


def strip_times(rows):
    return [{k: v for k, v in r.items() if "wall_time" not in k} for r in rows]


def finished(records) -> int:
    """Finished records, not the atomic writer's ".name.partial-*.json" of one."""
    return sum(not p.name.startswith(".") for p in records.glob("*.json"))


def test_sigkill_part_way_then_resume_gives_the_uninterrupted_summary(tmp_path):
    argv = [sys.executable, "-m", "studies.cli", *ARGS, "--starts", "20", "--jobs", "1"]
    total = 2 * 2 * 20
    killed_dir, clean_dir = tmp_path / "killed", tmp_path / "clean"
    proc = subprocess.Popen([*argv, "--out", str(killed_dir)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    records = killed_dir / "records"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if records.is_dir() and finished(records) >= total // 4:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the study ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(timeout=30) == -signal.SIGKILL
    finally:
        if proc.poll() is None:
            proc.kill()
    done = finished(records)
    assert total // 4 <= done < total and not (killed_dir / "summary.json").exists()
    resumed = subprocess.run([*argv, "--out", str(killed_dir)], capture_output=True, text=True, timeout=300)
    clean = subprocess.run([*argv, "--out", str(clean_dir)], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0 and clean.returncode == 0, resumed.stderr + clean.stderr
    assert strip_times(json.loads(resumed.stdout)["rows"]) == strip_times(json.loads(clean.stdout)["rows"])
    killed_summary = json.loads((killed_dir / "summary.json").read_text())
    clean_summary = json.loads((clean_dir / "summary.json").read_text())
    assert killed_summary["findings"] == clean_summary["findings"]
    by_name = lambda d: {p.name: engine.comparable(json.loads(p.read_text())) for p in (d / "records").glob("*.json")}
    assert by_name(killed_dir) == by_name(clean_dir)


def test_variants_from_toml_with_the_ground_free(tmp_path):
    from studies.config import load_config

    f = tmp_path / "r.toml"
    f.write_text('starts = 2\n[[variants]]\nname = "fixed"\n[[variants]]\nname = "free"\nground_mm = "none"\n'
                 'transmission_min_deg = 40.0\ntransmission_max_deg = 140.0\npoints = 90\n')
    config = load_config(RobustnessConfig, f)
    assert [v.name for v in config.variants] == ["fixed", "free"]
    fixed, free = config.variants
    assert fixed == Variant(name="fixed") and fixed.ground_mm == 280.0
    assert free.ground_mm is None and (free.transmission_min_deg, free.transmission_max_deg, free.points) == (40, 140, 90)
    assert free.problem("torque").fixes_ground is False
