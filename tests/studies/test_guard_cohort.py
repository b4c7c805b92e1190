"""The cohort study's pieces where a bug would hide: the counts over the records against a
count by hand, a cohort on another device, a redesign that fails (and one that stops at a
linkage that is not a crank-rocker), the cohort device's files against its dict, a setting
whose solve failed, a start that raises, and the tables' headers."""
from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from formulation.design import Design, LinkLengths
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.patient import LoadModel, Patient, check_device
from formulation.problem import ProblemConfig
from solvers.result import DesignResult
from studies import engine
from studies.patients import cohort as patient_cohort
from studies.patients import device as cohort_device
from studies.patients.cohort import CohortStudyConfig
from studies.patients.rows import CHECK_POINTS, check_summary, redesign
from table_cells import table_cells

PATIENTS = (("a", Patient(sex="female", height_m=1.55, mass_kg=50.0)),
            ("b", Patient(sex="male", height_m=1.80, mass_kg=90.0, arm_torque_nm=1.0)),
            ("c", Patient(sex="female", height_m=1.65, mass_kg=70.0, plantarflexion_deg=20.0, dorsiflexion_deg=10.0)))
#: an ankle window (89 + 89 deg) that no device in the box swings through
STIFF = Patient(sex="male", height_m=1.70, mass_kg=70.0, plantarflexion_deg=89.0, dorsiflexion_deg=89.0)


def test_the_counts_over_the_records_are_the_counts_by_hand(tmp_path):
    config = CohortStudyConfig(patients=PATIENTS, block_size=2, check_points=360, jobs=1)
    run = patient_cohort.run(config, tmp_path)
    rows = list(run.rows())
    by_hand = {k: sum(r["verdict"][k] == "pass" for r in rows) for k in patient_cohort.VERDICTS}
    assert by_hand["torque"] == 2 and by_hand["range"] == 2  # b's arm too weak; c's window too small
    counts = patient_cohort.aggregate(run.records(), config)
    assert counts == {"patients": 3, "passed": by_hand, "failed_redesign": 0}
    paths, written = patient_cohort.write_outputs(run, "patients", "caption", False)
    assert written == counts


def test_a_cohort_on_another_device_checks_that_device(tmp_path):
    mm = (280.0, 90.0, 235.0, 164.0)
    config = CohortStudyConfig(patients=PATIENTS[:1], design_mm=mm, check_points=360, jobs=1)
    (row,) = patient_cohort.run(config, tmp_path).rows()
    own = check_device(PATIENTS[0][1], Design(lengths=LinkLengths.from_mm(*mm)), LoadModel(), "window_centre", 360)
    assert row["lengths_mm"] == pytest.approx(list(mm), abs=1e-12)
    assert row == {"id": "a", **json.loads(json.dumps(check_summary(own)))}


def test_the_check_reports_stresses_in_megapascals():
    """The paper's design under the paper's subject: the crank's peak stress, 7.08 MPa by hand
    (tests/formulation/test_verdict_edges.py's beam model of Table 1), in MPa, not Pa."""
    from test_verdict_edges import PEAK_STRESS_PAPER, PAPER

    s = check_summary(check_device(PAPER, None))
    assert max(s["max_stress_mpa"].values()) == pytest.approx(PEAK_STRESS_PAPER / 1e6, rel=1e-9)
    assert 7.0 < max(s["max_stress_mpa"].values()) < 7.2


def _redesign_solver(points=36):
    return patient_cohort.redesign_solver("sqp", points, (50.0, 300.0))


def test_a_redesign_that_cannot_succeed_says_so_with_the_solver_s_status():
    solver = _redesign_solver()
    rd = redesign(STIFF, solver, LoadModel())
    assert rd["success"] is False and rd["target_range_deg"] == pytest.approx(0.9 * 178.0)
    res = rd["_result"]  # the best of the paper's start and REDESIGN_STARTS generated ones
    assert rd["status"] == res.status and rd["message"] == res.message and rd["max_violation"] == res.max_violation
    assert rd["status"] != "Solve_Succeeded" and res.extra.get("starts") == 4


class _StoppedAt:
    """A solver whose every solve stops, unverified, at the lengths ``x`` (mm)."""

    def __init__(self, x):
        self.config = ProblemConfig(objective="torque", points=36, lower_mm=50.0, upper_mm=300.0)
        self.x = tuple(x)

    def solve(self, x0=None, config=None, design=None, warm_start=None, seed=None):
        return DesignResult(solver="stub", objective="torque", x=self.x, fun=math.nan, success=False,
                            converged=False, status="Stopped", message="stopped", nit=1, nfev=1, wall_time_s=0.0,
                            x0=tuple(x0) if x0 is not None else None, seed=seed)


def test_a_redesign_that_stops_at_a_linkage_that_is_not_a_crank_rocker_has_no_numbers_but_its_lengths():
    from studies.patients.rows import public_json

    rd = redesign(STIFF, _StoppedAt((280.0, 150.0, 235.0, 164.0)), LoadModel())  # a triple-rocker
    assert public_json(rd) == {"success": False, "status": "Stopped", "message": "stopped",
                      "target_range_deg": pytest.approx(160.2), "lengths_mm": [280.0, 150.0, 235.0, 164.0],
                      "rocker_range_deg": None, "max_violation": None, "max_input_torque_nm": None,
                      "hand_torque_nm": None, "verdict": None, "time_ratio": None, "slow_ankle_motion": None}


def test_a_redesign_that_stops_at_a_crank_rocker_is_checked_there():
    x = (280.0, 100.0, 235.0, 164.0)
    rd = redesign(PATIENTS[0][1], _StoppedAt(x), LoadModel())
    chk = check_device(PATIENTS[0][1], Design(lengths=LinkLengths.from_mm(*x)), LoadModel(), "window_centre",
                       CHECK_POINTS)
    assert rd["success"] is False and rd["verdict"] == chk.verdict
    assert rd["hand_torque_nm"] == chk.hand_torque_nm and rd["max_input_torque_nm"] == chk.max_input_torque_nm
    assert rd["min_factor_of_safety"] == chk.min_factor_of_safety and rd["torque_margin"] == chk.torque_margin


def test_one_process_cache_keeps_one_redesign_solver_per_structure():
    """Two cohorts of other grids in one process (a worker's cache): each gets its own solver."""
    cache: dict = {}
    block = patient_cohort.plan(CohortStudyConfig(patients=PATIENTS[:1]))[0]
    coarse = CohortStudyConfig(patients=PATIENTS[:1], redesign=True, points=24, check_points=360)
    fine = dataclasses.replace(coarse, points=48)
    patient_cohort.solve_case(block, coarse, cache)
    shared = patient_cohort.solve_case(block, fine, cache)["redesign"][0]
    alone = patient_cohort.solve_case(block, fine, {})["redesign"][0]
    assert shared == alone
    assert len([k for k in cache if k[0] == "redesign"]) == 2


def test_the_redesigned_cohort_s_table_and_the_large_cohort_s_headers(tmp_path, monkeypatch):
    config = CohortStudyConfig(patients=PATIENTS[:2], redesign=True, points=24, check_points=360, jobs=1)
    run = patient_cohort.run(config, tmp_path / "r")
    patient_cohort.write_outputs(run, "patients", "caption", True)
    from studies.patients.rows import csv_columns

    with (tmp_path / "r" / "patients.csv").open() as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == list(csv_columns(True))
    for line, row in zip(table, run.rows(), strict=True):
        rd = row["redesign"]
        assert line["redesign_success"] == str(rd["success"]) and float(line["redesign_r2_mm"]) == rd["lengths_mm"][1]
        assert float(line["redesign_hand_torque_nm"]) == rd["hand_torque_nm"]
    from studies.patients.rows import TEX_COLUMNS

    header = table_cells((tmp_path / "r" / "patients.tex").read_text())["header"]
    assert header[-2:] == [r"Redesign swing (\ensuremath{^\circ})", "Redesign hand torque (N m)"]
    assert len(header) == len(TEX_COLUMNS) + 2  # the check's columns kept before the redesign's
    monkeypatch.setattr(patient_cohort, "TEX_MAX_ROWS", 1)
    patient_cohort.write_outputs(run, "patients", "caption", True)
    table = table_cells((tmp_path / "r" / "patients.tex").read_text())
    assert table["header"] == ["Verdict", "Pass", "Fail", r"Pass (\%)"]
    passed = {r[0]: int(r[1]) for r in table["rows"]}
    assert [r[3] for r in table["rows"]] == [f"{100 * passed[v] / 2:.1f}" for v in patient_cohort.VERDICTS]


# --- the cohort device ----------------------------------------------------------------------------------

DEVICE = dict(patients=PATIENTS, settings_deg=(40.0, 60.0), model=LoadModel(), base=Design(), points=24,
              bounds_mm=(50.0, 300.0), n_starts=2)


@pytest.fixture
def device():
    """Per test, not per module: mutmut charges a fixture's calls to the test that builds it."""
    return cohort_device.design_cohort_device(**DEVICE)


def test_the_cohort_device_s_files_hold_its_numbers(device, tmp_path):
    assert device["success"] and device["starts"] == 2 and device["successful_starts"] == 2
    assert device["objective"] == "torque" and device["settings_deg"] == [40.0, 60.0]
    # the objective, torque: the worst setting's peak crank torque (the hand's, times the 33:11 chain)
    assert device["fun"] == pytest.approx(max(s["max_input_torque_nm"] for s in device["settings"]), rel=1e-9)
    assert device["max_hand_torque_nm"] == pytest.approx(device["fun"] / 3.0, rel=1e-9)
    paths = cohort_device.write_cohort_device(tmp_path, device)
    assert [p.name for p in paths] == ["cohort_device.csv", "cohort_device.tex", "cohort_device.json"]
    rows = list(csv.DictReader(paths[0].open()))
    c = device["common_mm"]
    for row, s in zip(rows, device["settings"], strict=True):
        assert float(row["target_range_deg"]) == s["target_range_deg"]
        assert [float(row[k]) for k in ("ground_mm", "crank_mm", "coupler_mm", "rocker_mm")] == [
            c["ground"], s["crank_mm"], c["coupler"], c["rocker"]]
        assert float(row["gamma_min_deg"]) == s["transmission_angle_extremes_deg"][0]
        assert float(row["gamma_max_deg"]) == s["transmission_angle_extremes_deg"][1]
        assert float(row["max_input_torque_nm"]) == s["max_input_torque_nm"]
        assert float(row["max_hand_torque_nm"]) == s["max_hand_torque_nm"]
        assert float(row["rocker_range_deg"]) == s["rocker_range_deg"] and row["suits"] == " ".join(s["suits"])
    tex = table_cells(paths[1].read_text())
    assert [r[0] for r in tex["rows"]] == ["40", "60"] and tex["header"][-1] == "Suits"
    assert json.loads(paths[2].read_text())["settings_deg"] == [40.0, 60.0]
    assert isinstance(device["message"], str) and device["message"]
    assert device["verify_tolerance"] > 0 and device["max_violation"] <= device["verify_tolerance"]
    assert "(all verified); Suits: the patients whose window holds the swing" in " ".join(paths[1].read_text().split())
    failed = cohort_device.write_cohort_device(tmp_path / "failed", {**device, "success": False})
    assert "(NOT all verified); Suits:" in " ".join(failed[1].read_text().split())


def test_a_one_patient_cohort_writes_a_json_list_of_one(tmp_path):
    config = CohortStudyConfig(patients=PATIENTS[:1], check_points=360, jobs=1)
    run = patient_cohort.run(config, tmp_path / "one")
    patient_cohort.write_outputs(run, "patients", "caption", False)
    rows = json.loads((tmp_path / "one" / "patients.json").read_text())
    assert [r["id"] for r in rows] == [PATIENTS[0][0]]


def test_a_setting_whose_solve_failed_suits_no_one_and_has_no_time_ratio(device):
    config = cohort_device.device_config(DEVICE["patients"], DEVICE["settings_deg"], LoadModel(), Design(), 24,
                                         (50.0, 300.0), n_starts=2)
    cache: dict = {}
    results = [json.loads(json.dumps(cohort_device.solve_case(c, config, cache))) for c in cohort_device.plan(config)]
    for r in results:
        r["settings"][1]["lengths_mm"] = [280.0, None, 235.0, 164.0]  # where a failed solve left it
    out = cohort_device.with_patients(cohort_device.aggregate([{"result": r} for r in results], config),
                                      DEVICE["patients"], Design(), LoadModel(), "window_centre")
    assert out["settings"][0]["suits"] == device["settings"][0]["suits"] and out["settings"][0]["time_ratio"]
    assert out["settings"][1]["suits"] == [] and out["settings"][1]["patients"] == {}
    assert out["settings"][1]["time_ratio"] is None


def test_a_start_that_raises_stops_the_device_naming_it(tmp_path, monkeypatch):
    from solvers.multi_setting import MultiSettingSolver

    def broken(self, *args, **kwargs):
        raise RuntimeError("deliberate")

    monkeypatch.setattr(MultiSettingSolver, "solve", broken)
    with pytest.raises(RuntimeError, match=r"cohort device: 2 start\(s\) raised \(start-000: RuntimeError: "
                                           r"deliberate\); tracebacks in .*records/"):
        cohort_device.design_cohort_device(**DEVICE, out_dir=tmp_path)


def test_the_progress_option_reaches_the_engine(tmp_path, monkeypatch):
    seen = []
    run = engine.run

    def recording(*args, **kwargs):
        seen.append(kwargs.get("progress"))
        return run(*args, **kwargs)

    monkeypatch.setattr(engine, "run", recording)
    for progress in (True, False):
        cohort_device.design_cohort_device(**DEVICE, out_dir=tmp_path / str(progress), progress=progress)
    assert seen == [True, False]
    assert np.isfinite(seen.count(True))


class _Recording:
    """A redesign solver that records the start (lengths, mm) and the warm start of each solve;
    its solves end verified at lengths of their own (r2 = 100 mm + the target swing / 10, so
    each start names the patient it came from), but for the target swings in ``fail``."""

    def __init__(self, fail_targets=()):
        self.config = ProblemConfig(objective="torque", points=24, lower_mm=50.0, upper_mm=300.0)
        self.fail_targets = set(fail_targets)
        self.calls = []

    @staticmethod
    def lengths(target: float) -> tuple:
        return (280.0, 100.0 + target / 10.0, 235.0, 164.0)

    def solve(self, x0=None, config=None, design=None, warm_start=None, seed=None):
        target = round(config.target_range_deg, 6)
        self.calls.append((target, None if x0 is None else tuple(float(v) for v in x0), warm_start))
        ok = target not in self.fail_targets
        return DesignResult(solver="stub", objective="torque", x=self.lengths(target), fun=1.0, success=ok,
                            converged=ok, status="ok" if ok else "failed", message="", nit=1, nfev=1, wall_time_s=0.0)


#: three patients of three ankle windows (so three target swings, 72, 76.5 and 27 deg; redesigned
#: in the order c, a, b: by target swing)
CHAIN = (("a", Patient(sex="female", height_m=1.55, mass_kg=50.0)),
         ("b", Patient(sex="male", height_m=1.80, mass_kg=90.0, plantarflexion_deg=55.0)),
         ("c", Patient(sex="female", height_m=1.65, mass_kg=70.0, plantarflexion_deg=20.0, dorsiflexion_deg=10.0)))


def _chain(fail_first: bool):
    """The calls of the chain's redesigns by target swing, and the targets in redesign order."""
    config = CohortStudyConfig(patients=CHAIN, redesign=True, points=24, bounds_mm=(50.0, 300.0), check_points=360)
    order = sorted(round(0.9 * p.rom_deg, 6) for _, p in CHAIN)
    assert len(set(order)) == 3
    solver = _Recording(fail_targets=order[:1] if fail_first else ())
    cache = {("redesign", "sqp", 24, (50.0, 300.0), None): solver}
    result = patient_cohort.solve_case(patient_cohort.plan(config)[0], config, cache)
    calls = {}
    for target, x0, warm in solver.calls:
        calls.setdefault(target, []).append((x0, warm))
    assert list(calls) == order  # redesigned in the order of the target swing
    assert all(warm is None for c in calls.values() for _, warm in c)  # lengths only, no multipliers
    return calls, result["redesign"], order


def test_each_redesign_starts_from_the_previous_verified_one_in_the_block_s_order():
    calls, designs, (c, a, b) = _chain(fail_first=False)
    # c, the first: the paper's design; a from c's verified design, b from a's; one solve each
    assert calls[c] == [(PAPER_LENGTHS_MM, None)]
    assert calls[a] == [(_Recording.lengths(c), None)] and calls[b] == [(_Recording.lengths(a), None)]
    assert [d["success"] for d in designs] == [True] * 3


def test_a_failed_redesign_is_no_start():
    calls, designs, (c, a, b) = _chain(fail_first=True)
    assert designs[2]["success"] is False  # c, the file's third patient, failed from every start
    assert calls[c][0] == (PAPER_LENGTHS_MM, None) and len(calls[c]) > 2  # the paper's, then generated starts
    assert calls[a] == [(PAPER_LENGTHS_MM, None)]  # a starts from the paper's design: c's did not verify
    assert calls[b] == [(_Recording.lengths(a), None)]  # b from a's


def test_a_setting_suits_a_patient_when_their_own_check_passes_range_and_torque(device):
    for s in device["settings"]:
        lengths = LinkLengths.from_mm(*s["lengths_mm"])
        for pid, p in DEVICE["patients"]:
            v = check_device(p, dataclasses.replace(Design(), lengths=lengths), LoadModel(), "window_centre",
                             cohort_device.CHECK_POINTS).verdict
            assert (pid in s["suits"]) == (v["range"] == "pass" and v["torque"] == "pass"), (s["target_range_deg"], pid)
    assert any(s["suits"] for s in device["settings"])
    assert not all(len(s["suits"]) == len(DEVICE["patients"]) for s in device["settings"])  # both sides of the rule


def test_a_block_that_raises_is_named_and_its_patients_left_out_of_the_rows(tmp_path, monkeypatch):
    import studies.patients.cohort as module

    real = module.check_peaks

    def breaks_on_b(patients, *args, **kwargs):
        if any(p.arm_torque_nm == 1.0 for p in patients):
            raise RuntimeError("deliberate")
        return real(patients, *args, **kwargs)

    monkeypatch.setattr(module, "check_peaks", breaks_on_b)
    config = CohortStudyConfig(patients=PATIENTS, block_size=1, check_points=360, jobs=1)
    run = patient_cohort.run(config, tmp_path)
    assert run.errors == ["patients-000001-000001"]
    assert [r["id"] for r in run.rows()] == ["a", "c"] and len(list(run.records())) == 2
