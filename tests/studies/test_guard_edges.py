"""Rules tested where they bind: the classical study with its upper length bound active and
relaxed (against the textbook construction scanned inside the box, tests/classical_scan.py),
and the time ratio of linkages that are not crank-rockers (by the Grashof definitions typed
here): no number, a reason, never NaN, in the model, in a result and on the command line."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from classical_scan import best_of_family
from formulation.time_ratio import stroke_times_mm, undefined_reason
from solvers.result import DesignResult
from studies.classical import ClassicalConfig, Case, solve_case

#: swing 60 deg, Q = 2, the rocker turning with the crank in the slow stroke: the optimum's
#: rocker is sqrt(1.5) = 1.2247 grounds (the scan), so a box to 1.1 grounds binds on it
SWING, Q, FAMILY, GROUND = 60.0, 2.0, "with-crank", 100.0


@pytest.mark.parametrize("upper_mm", [110.0, 1000.0])
def test_the_classical_cell_with_its_upper_bound_active_and_relaxed(upper_mm):
    scan = best_of_family(SWING, Q, FAMILY, box=(0.0, upper_mm / GROUND))
    free = best_of_family(SWING, Q, FAMILY)
    config = ClassicalConfig(swings_deg=(SWING,), time_ratios=(Q,), ground_mm=GROUND, upper_mm=upper_mm, jobs=1)
    cell = solve_case(Case(SWING, Q, FAMILY), config, {})
    assert cell["attained"] and cell["success"]
    assert cell["deviation_deg"] == pytest.approx(scan["deviation_deg"], abs=1e-6)
    assert np.allclose(cell["lengths_mm"], GROUND * scan["lengths"], atol=0.01)
    if upper_mm == 110.0:  # bound: the rocker on it, the deviation worse than the free optimum's
        assert free["lengths"][3] * GROUND > upper_mm  # the reference: the free optimum lies past the box
        assert cell["on_box"] == ["rocker"] and cell["lengths_mm"][3] == pytest.approx(upper_mm, abs=1e-6)
        assert cell["deviation_deg"] > free["deviation_deg"] + 1.0
    else:  # relaxed: the free optimum, its rocker past the old bound, nothing on the box
        assert cell["on_box"] == [] and cell["lengths_mm"][3] > 110.0
        assert cell["deviation_deg"] == pytest.approx(free["deviation_deg"], abs=1e-6)


def test_a_coupler_on_the_upper_bound_is_named_so():
    """Swing 120 deg, Q = 1.3: the free optimum's coupler is 1.0132 grounds; a box to 101 mm
    holds it at the bound, and the cell's value is the scan's inside that box."""
    scan = best_of_family(120.0, 1.3, FAMILY, box=(0.0, 1.01))
    config = ClassicalConfig(swings_deg=(120.0,), time_ratios=(1.3,), ground_mm=GROUND, upper_mm=101.0, jobs=1)
    cell = solve_case(Case(120.0, 1.3, FAMILY), config, {})
    assert best_of_family(120.0, 1.3, FAMILY)["lengths"][2] * GROUND > 101.0
    assert cell["on_box"] == ["coupler"] and cell["deviation_deg"] == pytest.approx(scan["deviation_deg"], abs=1e-6)


def test_a_cell_near_its_dead_centres_is_solved_as_the_kinematic_problem():
    """Swing 170 deg at Q = 5: the optimum's least transmission angle is 0.56 deg, where any real
    load's forces grow without bound (under the paper's 89.7 N load the stress rows make the NLP
    infeasible); the study solves the textbook's kinematic problem (a 1 N load) and finds the
    scan's optimum."""
    scan = best_of_family(170.0, 5.0, FAMILY)
    config = ClassicalConfig(swings_deg=(170.0,), time_ratios=(5.0,), jobs=1)
    cell = solve_case(Case(170.0, 5.0, FAMILY), config, {})
    assert 89.0 < scan["deviation_deg"] < 90.0
    assert cell["attained"] and cell["deviation_deg"] == pytest.approx(scan["deviation_deg"], abs=1e-6)


class _SolvedAt:
    """The process's solvers, each solve a verified optimum at the lengths ``x`` (mm)."""

    def __init__(self, x):
        self.x = tuple(x)

    def get(self, problem, name):
        return self

    def solve(self, x0, config=None, design=None):
        return DesignResult(solver="stub", objective="transmission", x=self.x, fun=45.0, success=True, converged=True,
                            status="Solve_Succeeded", message="", nit=1, nfev=1, wall_time_s=0.0)


@pytest.mark.parametrize("above_mm, on_box", [(1e-6, ["crank"]), (1e-6 + 2.0**-40, [])])
def test_a_length_within_the_tolerance_of_a_bound_counts_as_on_it(above_mm, on_box):
    """BOX_TOLERANCE_MM (1e-6 mm), inclusive: a crank exactly that far above the lower bound is
    on the box, one 2^-40 mm farther is not (a lower bound of 2^-30 mm, so both sums are exact)."""
    from studies.classical import BOX_TOLERANCE_MM

    lower = 2.0**-30
    assert (lower + above_mm) - lower == above_mm and BOX_TOLERANCE_MM == 1e-6
    config = ClassicalConfig(swings_deg=(SWING,), time_ratios=(1.3,), lower_mm=lower, starts=1, jobs=1)
    cell = solve_case(Case(SWING, 1.3, FAMILY), config, {"solvers": _SolvedAt((100.0, lower + above_mm, 150.0, 120.0))})
    assert cell["on_box"] == on_box


def test_the_box_binds_in_the_study_s_outputs_too(tmp_path):
    from studies.classical import run_study
    from studies.classical.outputs import aggregate

    import csv

    from studies.classical.outputs import write_outputs

    config = ClassicalConfig(swings_deg=(SWING,), time_ratios=(Q,), ground_mm=GROUND, upper_mm=110.0, jobs=1)
    summary = aggregate(run_study(config, tmp_path).records, config)
    on_box = [c for c in summary["cells"] if c["on_box"]]
    assert [c["stroke"] for c in on_box] == [FAMILY] and summary["unverified"] == []
    assert ("cells with a length on the box (the box's value, not the classical optimum): "
            f"{SWING:g} deg / Q {Q:g} / {FAMILY}" in summary["findings"]), summary["findings"]
    # the same in the files a reader opens: the CSV's on_box column, the table's family header
    write_outputs(summary, config, tmp_path / "out")
    rows = list(csv.DictReader((tmp_path / "out" / "cases.csv").open()))
    assert {r["slow_stroke"]: r["on_box"] for r in rows} == {FAMILY: "rocker", "against-crank": ""}
    header = next(line for line in (tmp_path / "out" / "classical.tex").read_text().splitlines() if "&" in line)
    assert [cell.strip() for cell in header.rstrip(" \\").split("&")][1:] == ["Slow stroke: rocker turning",
                                                                              f"Q = {Q:g}"], header


def test_the_family_starts_run_from_one_end_of_the_family_in_the_box_to_the_other():
    """config.starts members spread along the family inside the box, both ends among them
    (the construction's members, recomputed here), fewer only when fewer are inside."""
    from formulation.time_ratio import dead_centre_family
    from studies.classical import FAMILY_SAMPLES, family_starts

    for starts, upper in ((3, 300.0), (5, 300.0), (50, 300.0)):
        config = ClassicalConfig(swings_deg=(SWING,), time_ratios=(1.3,), ground_mm=GROUND, upper_mm=upper,
                                 starts=starts, jobs=1)
        got, n = family_starts(Case(SWING, 1.3, FAMILY), config)
        members = GROUND * dead_centre_family(math.radians(SWING), 1.3, FAMILY, FAMILY_SAMPLES[0])
        inside = members[np.all((members >= config.lower_mm) & (members <= config.upper_mm), axis=1)]
        assert n == len(inside) > 2
        assert len(got) == min(starts, n)
        np.testing.assert_array_equal(got[0], inside[0])
        np.testing.assert_array_equal(got[-1], inside[-1])


def test_the_grid_options_take_at_most_their_number_of_values():
    """MAX_GRID_VALUES values are a grid; one more is refused naming the option and the limit."""
    from studies.classical import MAX_GRID_VALUES
    from studies.classical.cli import COMMAND
    from studies.cli import build_parser
    from studies.validate import UsageError

    def config(values):
        argv = ["classical", "--swings-deg", *(f"{v:g}" for v in values)]
        return COMMAND.config_from_args(build_parser("classical").parse_args(argv))

    values = [1.0 + k for k in range(MAX_GRID_VALUES)]
    assert config(values).swings_deg == tuple(values)
    with pytest.raises(UsageError, match=rf"^--swings-deg: {MAX_GRID_VALUES + 1} values; expected at most "
                                         rf"{MAX_GRID_VALUES}$"):
        config(values + [100.5])


# --- the time ratio of what is not a crank-rocker -----------------------------------------------------

#: one linkage (mm) of each Grashof class, with the class by its definition: s + l against
#: p + q, and which link is the shortest (the crank r2 must be, for a crank-rocker)
NOT_CRANK_ROCKERS = {
    "double-crank": (60.0, 100.0, 90.0, 80.0),  # s + l = 160 < 170, the ground shortest
    "grashof-double-rocker": (100.0, 90.0, 60.0, 80.0),  # the coupler shortest
    "rocker-crank": (100.0, 90.0, 80.0, 60.0),  # the rocker shortest
    "change-point": (230.20907890277115, 100.0, 169.79092109722885, 300.0),  # s + l = p + q = 400
    "triple-rocker": (280.0, 150.0, 235.0, 164.0),  # s + l = 430 > 399: nothing turns fully
}


def _grashof_by_hand(r) -> str:
    s, l = min(r), max(r)
    if math.isclose(s + l, sum(r) - s - l, rel_tol=1e-12):
        return "change-point"
    if s + l > sum(r) - s - l:
        return "triple-rocker"
    return {0: "double-crank", 1: "crank-rocker", 2: "grashof-double-rocker", 3: "rocker-crank"}[r.index(s)]


@pytest.mark.parametrize("cls", NOT_CRANK_ROCKERS)
def test_a_linkage_that_is_not_a_crank_rocker_has_no_time_ratio_and_says_why(cls):
    r = NOT_CRANK_ROCKERS[cls]
    assert _grashof_by_hand(list(r)) == cls  # the reference first
    times = stroke_times_mm(r)
    assert times["time_ratio"] is None and times["slow_stroke"] is None and times["slow_ankle_motion"] is None
    assert times["with_crank_stroke_deg"] is None and times["against_crank_stroke_deg"] is None
    assert times["undefined"] == undefined_reason(r) == f"not a crank-rocker ({cls}): the rocker has no two strokes"
    json.dumps(times, allow_nan=False)


def test_a_crank_rocker_has_a_time_ratio_and_no_reason_and_bad_lengths_have_a_reason():
    times = stroke_times_mm((280.0, 104.0, 235.0, 164.0))
    assert times["undefined"] is None and times["time_ratio"] == pytest.approx(1.0948, abs=5e-5)
    for bad in ((280.0, 104.0, 235.0), (280.0, -1.0, 235.0, 164.0), (280.0, 0.0, 235.0, 164.0),
                (280.0, math.nan, 235.0, 164.0), (280.0, None, 235.0, 164.0), (2001.0, 104.0, 235.0, 164.0)):
        assert stroke_times_mm(bad)["time_ratio"] is None
        assert undefined_reason(bad) == "not four link lengths in (0, 2000] mm"


def test_lengths_in_mm_give_the_time_ratio_of_the_same_lengths_in_metres_bit_for_bit():
    """Read as float64 whatever array they come in (a float32 result, integers), divided by 1000."""
    from formulation.time_ratio import stroke_times

    mm = np.array([280.0, 104.0, 235.0, 164.0], dtype=np.float32)
    expected = stroke_times(*(mm.astype(np.float64) / 1000.0))
    assert stroke_times_mm(mm) == expected and stroke_times_mm(list(map(float, mm))) == expected
    assert stroke_times_mm([280, 104, 235, 164]) == stroke_times(0.28, 0.104, 0.235, 0.164)
    assert stroke_times_mm([200.0, 50.0, 180.0, 150.0]) == stroke_times(0.2, 0.05, 0.18, 0.15)  # another scale
    # would round differently here (the time ratio is scale-free only in exact arithmetic)


@pytest.mark.parametrize("cls", NOT_CRANK_ROCKERS)
def test_a_result_that_stopped_at_such_a_linkage_reports_null_not_nan(cls):
    res = DesignResult(solver="de", objective="paper", x=tuple(NOT_CRANK_ROCKERS[cls]), fun=math.nan, success=False,
                       converged=False, status="failed", message="stopped", nit=1, nfev=1, wall_time_s=0.1)
    d = res.to_dict()
    assert d["time_ratio"] is None and d["slow_stroke"] is None
    json.dumps(d, allow_nan=False)


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "studies.cli", *argv], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("cls", ["double-crank", "grashof-double-rocker"])
def test_analyze_refuses_a_drag_link_or_a_double_rocker_in_one_line(cls, assert_cli_error):
    proc = _cli("analyze", "--lengths", *(f"{v:g}" for v in NOT_CRANK_ROCKERS[cls]), "--json")
    assert_cli_error(proc.returncode, proc.stdout, proc.stderr, "analyze")
    assert f"not a crank-rocker ({cls})" in proc.stderr


def test_optimize_that_stops_at_a_change_point_prints_no_nan():
    """The paper's printed DE reading ends on a change-point linkage (s + l = p + q): the text
    output says the numbers are not defined, and why (the JSON's nulls: the DesignResult test
    above); exit 1."""
    text = _cli("optimize", "--solver", "de", "--objective", "paper", "--paper-reading", "printed", "--points", "36")
    assert text.returncode == 1 and text.stdout.startswith("FAILURE: de-paper-printed")
    assert "nan" not in text.stdout.lower()
    assert "not defined, not a crank-rocker (change-point): the rocker has no two strokes" in text.stdout


def test_a_patients_redesign_that_stopped_at_such_a_linkage_prints_no_nan(capsys):
    from formulation.patient import Patient, check_device
    from studies.patients import _print_one
    from studies.patients.rows import check_summary

    s = check_summary(check_device(Patient(height_m=1.7, mass_kg=70.0, sex="male"), None))
    times = stroke_times_mm(NOT_CRANK_ROCKERS["triple-rocker"])
    s["redesign"] = {"success": False, "status": "Infeasible_Problem_Detected",
                     "lengths_mm": [280.0, 150.0, 235.0, 164.0], "rocker_range_deg": None, "target_range_deg": 72.0, "time_ratio": times["time_ratio"],
                     "hand_torque_nm": None}
    _print_one(s)
    out = capsys.readouterr().out
    assert "nan" not in out.lower() and "redesign              280.00 / 150.00 / 235.00 / 164.00 mm, not a " \
        "crank-rocker (target swing 72.0000 deg), NOT verified (Infeasible_Problem_Detected)" in out


# --- the classical study's records and files say what each cell is ----------------------------------------

def test_each_kind_of_cell_is_recorded_and_written_as_what_it_is(tmp_path):
    """Swing 110 deg at Q = 1 (the closed-form limit), 1.5 with the crank (an NLP optimum) and
    1.5 against it (no crank-rocker: the scan finds none either): each record's kind, status
    and lengths, the summary's findings, and cases.csv cell by cell."""
    import csv

    from studies.classical import run_study
    from studies.classical.outputs import aggregate, write_outputs

    assert best_of_family(110.0, 1.5, "against-crank") is None  # the reference: an empty family
    config = ClassicalConfig(swings_deg=(110.0,), time_ratios=(1.0, 1.5), starts=1, jobs=1)
    outcome = run_study(config, tmp_path / "run")
    records = {r["name"]: r["result"] for r in outcome.records}
    limit, nlp, empty = (records["swing110-q1.0000-neither"], records["swing110-q1.5000-with-crank"],
                         records["swing110-q1.5000-against-crank"])
    assert limit["kind"] == "limit" and limit["deviation_deg"] == 55.0 and limit["lengths_mm"] is None
    assert nlp["kind"] == "nlp" and nlp["attained"] and len(nlp["lengths_mm"]) == 4
    assert empty == {"kind": "none", "deviation_deg": None, "attained": False, "success": False, "lengths_mm": None,
                     "status": "no_crank_rocker", "family_members": 0}
    summary = write_outputs(aggregate(outcome.records, config), config, tmp_path / "out")
    assert [c["status"] for c in summary["cells"]] == ["limit", nlp["status"], "no_crank_rocker"]
    assert summary["unverified"] == []
    assert summary["findings"][-1] == "1 cells without a verified crank-rocker: 110 deg / Q 1.5 / against-crank"
    rows = list(csv.DictReader((tmp_path / "out" / "cases.csv").open()))
    assert [(r["slow_stroke"], r["status"]) for r in rows] == [("neither", "limit"), ("with-crank", nlp["status"]),
                                                               ("against-crank", "no_crank_rocker")]
    assert float(rows[0]["deviation_deg"]) == 55.0 and rows[0]["attained"] == "False" and rows[0]["crank_mm"] == ""
    assert float(rows[1]["deviation_deg"]) == nlp["deviation_deg"]
    assert float(rows[1]["least_transmission_deg"]) == 90.0 - nlp["deviation_deg"]
    assert [float(rows[1][k]) for k in ("ground_mm", "crank_mm", "coupler_mm", "rocker_mm")] == nlp["lengths_mm"]
    assert rows[2]["deviation_deg"] == "" and rows[2]["crank_mm"] == ""
    assert aggregate(outcome.records, config)["cells"] == summary["cells"]


@pytest.mark.parametrize("field, value, says", [
    ("swings_deg", (0.0,), "ClassicalConfig.swings_deg = (0.0,): expected 1..60 finite numbers in (0, 180]"),
    ("time_ratios", (0.99,), "ClassicalConfig.time_ratios = (0.99,): expected 1..60 finite numbers in [1, 5]"),
    ("solver", "de", "ClassicalConfig.solver = 'de': expected one of ('ipopt', 'sqp', 'ipopt-exchange', "
                     "'sqp-exchange')"),
])
def test_a_classical_config_refuses_a_value_past_its_edge_naming_it(field, value, says):
    with pytest.raises(ValueError) as err:
        ClassicalConfig(**{field: value})
    assert str(err.value) == says


def test_the_classical_command_takes_its_box_and_says_what_a_value_past_an_edge_is(tmp_path, capsys):
    from studies.cli import main

    out = tmp_path / "c"
    assert main(["classical", "--swings-deg", "60", "--time-ratios", "2", "--bounds-mm", "5", "110", "--out", str(out),
                 "--jobs", "1", "--no-progress"]) == 0
    assert "the box's value, not the classical optimum" in capsys.readouterr().out
    for argv, says in ((["--swings-deg", "180"], "--swings-deg = 180: expected values in (0, 180) deg"),
                       (["--time-ratios", "0.5"], "--time-ratios = 0.5: expected values in [1, 5] (the slow stroke's "
                                                  "time over the fast one's, >= 1 by definition)")):
        assert main(["classical", *argv, "--out", str(tmp_path / "bad")]) == 2
        assert capsys.readouterr().err.strip() == f"ankle-design classical: error: {says}"


def test_the_published_example_table_has_its_units():
    from studies.classical.outputs import published_example

    rows = published_example(ClassicalConfig(starts=1))["rows"]
    assert [(r["quantity"], r["unit"]) for r in rows] == [("crank", "mm"), ("coupler", "mm"), ("rocker", "mm"),
                                                          ("least transmission angle", "°")]


# --- the time ratio's own pieces -----------------------------------------------------------------------------

def test_a_family_is_sampled_at_the_interior_points_of_its_parameter():
    """``count`` candidates per side at beta = k / (count + 1) of its range: one candidate is the
    middle one, which three candidates hold as their middle one too."""
    from formulation.time_ratio import dead_centre_family

    one = dead_centre_family(math.radians(60.0), 1.3, FAMILY, 1)
    three = dead_centre_family(math.radians(60.0), 1.3, FAMILY, 3)
    assert 1 <= len(one) <= 2 and len(three) <= 6
    for member in one:
        assert any(np.allclose(member, m, rtol=0, atol=1e-15) for m in three)


@pytest.mark.parametrize("swing, q", [(26.0, 1.3), (60.0, 3.0), (84.0, 1.5)])
def test_the_finest_sampling_of_a_family_keeps_only_crank_rockers_of_its_swing(swing, q):
    """At the study's second count (8192 per side) these families hold candidates the checks
    must drop: one whose closed-form swing is 1e-7 deg off (26 deg, Q = 1.3) and ones whose
    rotation margin is exactly 0.0, change points (60 deg, Q = 3; 84 deg, Q = 1.5)."""
    import independent
    from formulation.time_ratio import dead_centre_family

    members = dead_centre_family(math.radians(swing), q, FAMILY, 8192)
    assert len(members) > 1000
    for r1, r2, r3, r4 in members:
        assert min(r3 + r4 - r1 - r2, r1 + r4 - r2 - r3, r1 + r3 - r2 - r4) > 0.0
        assert math.degrees(independent.rocker_range_rad(r1, r2, r3, r4)) == pytest.approx(swing, abs=1e-8)


def test_a_family_is_drawn_without_a_floating_point_warning():
    import warnings

    from formulation.time_ratio import dead_centre_family

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for swing, q, count in ((30.0, 1.05, 64), (110.0, 1.5, 64), (170.0, 5.0, 64), (0.1, 3.0, 8192)):
            for family in ("with-crank", "against-crank"):  # a 0.1 deg swing at Q = 3: candidates whose
                dead_centre_family(math.radians(swing), q, family, count)  # triangles do not close


@pytest.mark.parametrize("bounds, stroke, forms", [
    ((1.2, 1.2), "either", (("time_ratio", "square"),)),
    ((1.0, 1.0), "either", (("time_ratio", "signed"),)),  # Q = 1 exactly: alpha = 0, both families share it
    ((1.0, 1.2), "either", (("time_ratio_max", "square"),)),  # alpha^2 >= 0 always holds: no lower row
    ((1.1, 1.2), "either", (("time_ratio_min", "square"), ("time_ratio_max", "square"))),
    ((1.0, 1.2), "with-crank", (("time_ratio_min", "signed"), ("time_ratio_max", "signed"))),  # the sign binds
    ((1.1, 1.1), "against-crank", (("time_ratio", "signed"),)),
])
def test_the_time_ratio_rows_a_requirement_makes(bounds, stroke, forms):
    """formulation.time_ratio's docstring: signed rows for one family (s alpha >= alpha(LO) keeps
    the family even at LO = 1), square rows for either, no lower square row when Q may be 1."""
    from formulation.time_ratio import row_forms

    assert row_forms(bounds, stroke) == forms
