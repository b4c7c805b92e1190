"""The public API (ankle_design) against its independent sources: the CLI's JSON for the same
inputs (a separate process, argument parsing and serialisation included), cold solves for a
warm-started sweep, and the doctests of every public function."""
from __future__ import annotations

import doctest
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from studies.engine import comparable
from solvers.json_data import jsonable

import ankle_design as ad
import ankle_design.api


def cli_json(*argv, cwd=None) -> object:
    proc = subprocess.run([sys.executable, "-m", "studies.cli", *argv], capture_output=True, text=True,
                          cwd=cwd, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_doctests_of_the_public_api(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write only into temp dirs; this keeps stray files out
    # the modules that define the public names (ankle_design.api and the siblings it re-exports)
    modules = {sys.modules[getattr(ad, n).__module__] for n in ad.__all__
               if getattr(getattr(ad, n), "__module__", "").startswith("ankle_design")}
    assert ankle_design.api in modules
    results = [doctest.testmod(m, optionflags=doctest.ELLIPSIS) for m in sorted(modules, key=lambda m: m.__name__)]
    assert sum(r.attempted for r in results) >= 20  # every public function has an example
    assert sum(r.failed for r in results) == 0
    public = [getattr(ad, n) for n in ad.__all__ if callable(getattr(ad, n)) and not isinstance(getattr(ad, n), type)]
    for fn in public:
        assert fn.__doc__ and ">>>" in fn.__doc__, f"{fn.__name__} has no doctest"


def test_analyze_matches_the_cli_json():
    lengths, load, arm = (270.0, 100.0, 240.0, 170.0), 120.0, 150.0
    cli = cli_json("analyze", "--json", "--points", "72", "--lengths", *map(str, lengths), "--load", str(load),
                   "--load-arm", str(arm))
    design = ad.Design(lengths=ad.LinkLengths.from_mm(*lengths), load=ad.ExternalLoad(force_n=load, arm_m=arm / 1000))
    a = ad.analyze(design, points=72)
    s = a.summary()
    for key in ("rocker_range_deg", "max_input_torque_nm", "max_hand_torque_nm", "min_eigen_margin"):
        assert s[key] == pytest.approx(cli[key], rel=1e-12), key
    assert s["transmission_angle_extremes_deg"] == pytest.approx(cli["transmission_angle_extremes_deg"], rel=1e-12)
    df = ad.cycle_frame(a)
    for col in ("theta2_deg", "theta4_deg", "gamma_deg"):
        np.testing.assert_allclose(df[col], cli["cycle"][col], atol=1e-6)  # the CLI rounds to 6 places
    np.testing.assert_allclose(df["input_torque_nm"], cli["cycle"]["input_torque_nm"], atol=1e-9)


@pytest.mark.parametrize("solver", ["ipopt", "ipopt-exchange"])
def test_solve_matches_the_cli_json(solver):
    cli = cli_json("optimize", "--json", "--solver", solver, "--objective", "compact", "--points", "24",
                   "--starts", "3", "--seed", "5", "--target-range-deg", "70", "--load", "90")
    problem = ad.Problem(objective="compact", points=24, target_range_deg=70.0)
    r = ad.solve(problem, solver=solver, starts=3, seed=5,
                 design=ad.Design(load=ad.ExternalLoad(force_n=90.0)))
    assert cli["success"] is True and r.success
    np.testing.assert_allclose(r.x, cli["x"], rtol=1e-9)
    assert r.fun == pytest.approx(cli["fun"], rel=1e-9)
    assert r.nit == cli["nit"] and r.status == cli["status"] and r.solver == cli["solver"]
    assert r.rocker_range_deg == pytest.approx(70.0, abs=1e-6)  # the requested swing


def test_solve_de_matches_the_cli_json():
    cli = cli_json("optimize", "--json", "--solver", "de", "--objective", "compact", "--seed", "3",
                   "--points", "24")
    r = ad.solve(ad.Problem(objective="compact", points=24), solver="de", seed=3)
    np.testing.assert_allclose(r.x, cli["x"], rtol=1e-12)
    assert r.success == cli["success"] and r.nfev == cli["nfev"]


@pytest.mark.parametrize("objective,ground", [("compact", None), ("transmission", 280.0)])
def test_warm_sweep_gives_the_cold_optima(objective, ground):
    problem = ad.Problem(objective=objective, points=36, ground_mm=ground)
    values = [66.0, 72.0, 78.0, 84.0]
    warm = ad.sweep(problem, "target_range_deg", values, warm_start=True)
    assert warm.builds == 1
    # the warm solves really were warm (otherwise this test could not fail for warm starts)
    assert all(r.extra["warm_started"] for r in warm.results[1:])
    for v, w in zip(values, warm.results):
        cold = ad.solve(ad.Problem(objective=objective, points=36, ground_mm=ground, target_range_deg=v), starts=4)
        assert cold.success and w.success, (v, cold.message, w.message)
        np.testing.assert_allclose(w.x, cold.x, rtol=1e-6)
        assert w.fun == pytest.approx(cold.fun, rel=1e-6)
        assert w.rocker_range_deg == pytest.approx(v, abs=1e-6)
    df = warm.to_frame()
    assert list(df["target_range_deg"]) == values
    np.testing.assert_allclose(df["r2_mm"], [r.x[1] for r in warm.results])


def test_cold_sweep_matches_separate_solves():
    problem = ad.Problem(objective="compact", points=24)
    s = ad.sweep(problem, "transmission_min_deg", [35.0, 40.0], warm_start=False, starts=3, seed=2)
    assert not any(r.extra.get("warm_started") for r in s.results)
    for v, r in zip(s.values, s.results):
        alone = ad.solve(ad.Problem(objective="compact", points=24, transmission_min_deg=v), starts=3, seed=2)
        np.testing.assert_allclose(r.x, alone.x, rtol=1e-9)
        assert r.transmission_angle_extremes_deg[0] >= v - 1e-6


def test_sweep_refuses_a_structural_parameter():
    with pytest.raises(ValueError, match="structure"):
        ad.sweep(ad.Problem(points=24), "points", [24, 36])
    with pytest.raises(ValueError, match="field of ProblemConfig"):
        ad.sweep(ad.Problem(points=24), "target_range", [60.0])


def test_tolerance_matches_the_cli_json():
    cli = cli_json("tolerance", "--json", "--samples", "300", "--seed", "4")
    s = ad.tolerance(ad.ToleranceConfig(samples=300, seed=4))
    assert s.summary["range_std_deg"] == pytest.approx(cli["range_std_deg"], rel=1e-12)
    assert s.summary["p_range_at_least_measured"] == pytest.approx(cli["p_range_at_least_measured"], rel=1e-12)
    df = s.to_frame()
    np.testing.assert_allclose(df["range_std_deg"], [c["range_std_deg"] for c in cli["classes"]], rtol=1e-12)


def test_patients_match_the_cli_cohort(tmp_path):
    csv = tmp_path / "cohort.csv"
    csv.write_text("id,sex,height_m,mass_kg,plantar_deg,dorsi_deg\nP1,female,1.55,52,40,20\n"
                   "P2,male,1.92,110,50,30\n")
    cli = cli_json("patients", "--cohort", str(csv), "--out", str(tmp_path / "cli"), "--json", "--redesign",
                   "--points", "36")
    s = ad.patients(ad.PatientsConfig(patients=ad.read_cohort(csv), redesign=True, points=36), tmp_path / "api")
    df = s.to_frame()
    assert list(df["id"]) == [r["id"] for r in cli]
    np.testing.assert_allclose(df["hand_torque_nm"], [r["hand_torque_nm"] for r in cli], rtol=1e-12)
    np.testing.assert_allclose(df["redesign_r2_mm"], [r["redesign"]["lengths_mm"][1] for r in cli], rtol=1e-9)
    assert list(df["verdict_overall"]) == [r["verdict"]["overall"] for r in cli]
    assert (tmp_path / "api" / "patients.csv").read_text() == (tmp_path / "cli" / "patients.csv").read_text()


def test_compare_writes_what_the_cli_writes(tmp_path):
    common = dict(seeds=(0,), objectives=("compact",), points=24, ipopt_starts=2, de_maxiter=30)
    cfg = tmp_path / "c.toml"
    cfg.write_text("seeds = [0]\nobjectives = [\"compact\"]\npoints = 24\nipopt_starts = 2\nde_maxiter = 30\n"
                   "paper_readings = false\nband_reference = false\nexchange = false\n")
    proc = subprocess.run([sys.executable, "-m", "studies.cli", "compare", "--config", str(cfg), "--out",
                           str(tmp_path / "cli"), "--jobs", "1", "--no-progress"], capture_output=True, text=True,
                          timeout=120)
    # DE stopped at 30 generations ends unverified: the command says so, exit 1 (its files all written)
    assert proc.returncode == 1 and "rows without a verified design: 1 (compact/de)" in proc.stderr, proc.stderr
    s = ad.compare(ad.CompareConfig(**common, paper_readings=False, band_reference=False, exchange=False, jobs=1),
                   tmp_path / "api")
    df = s.to_frame().set_index("solver")
    cli_cases = pd.read_csv(tmp_path / "cli" / "cases.csv").set_index("solver")
    for solver in ("ipopt", "de"):
        assert df.loc[solver, "fun"] == pytest.approx(cli_cases.loc[solver, "fun"], rel=1e-12), solver
        np.testing.assert_allclose(df.loc[solver, ["r1_mm", "r2_mm", "r3_mm", "r4_mm"]].astype(float),
                                   cli_cases.loc[solver, ["r1_mm", "r2_mm", "r3_mm", "r4_mm"]].astype(float),
                                   rtol=1e-12)
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert s.summary["findings"] == cli_summary["findings"]
    # the summary's rows (one per objective and solver) as the command writes them, timings aside
    rows = json.loads(json.dumps(jsonable(s.summary["rows"])))
    assert rows and comparable(rows) == comparable(cli_summary["rows"])
