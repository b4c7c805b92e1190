"""The classical study's rules and outputs where they bind, each against a value written out
by hand: a family member on the box's edge is inside it, the records' shape (the Q = 1 limit
in closed form, no multipliers), the findings and the table's marks over hand-made records,
the published example's caption, and a grid refused naming what was given."""
from __future__ import annotations

import math

import numpy as np
import pytest

from formulation.time_ratio import dead_centre_family
from solvers.result import DesignResult
from studies.classical import FAMILIES, UNIT, Case, ClassicalConfig, check_grid, family_starts, solve_case
from studies.classical.outputs import aggregate, example_caption, published_example, table_rows
from studies.validate import FieldError

CASE = Case(80.0, 1.25, "with-crank")


def _members(config: ClassicalConfig, count: int = 256) -> np.ndarray:
    return config.ground_mm * dead_centre_family(math.radians(CASE.swing_deg), CASE.time_ratio, CASE.stroke, count)


@pytest.mark.parametrize("edge", ["lower", "upper"])
def test_a_family_member_on_the_box_s_edge_is_inside_the_box(edge):
    """The box is closed: a member one of whose lengths equals a bound is a start. The bound is
    set to exactly such a length (the smallest of all members' lengths, or the smallest of the
    members' largest lengths above the ground), so one member sits on it."""
    members = _members(ClassicalConfig())
    if edge == "lower":
        lo, hi = float(members.min()), 1000.0
    else:
        tops = members.max(axis=1)
        lo, hi = 5.0, float(tops[tops > 100.0].min())
    config = ClassicalConfig(lower_mm=lo, upper_mm=hi, starts=1)
    inside = [row for row in members if min(row) >= lo and max(row) <= hi]  # the closed box, by hand
    on_edge = [row for row in inside if lo in row or hi in row]
    assert len(on_edge) == 1
    starts, found = family_starts(CASE, config)
    assert found == len(inside)
    np.testing.assert_array_equal(starts[0], inside[0])


def test_the_unit_time_ratio_record_is_the_closed_form_limit_not_attained():
    """Q = 1: no optimum; the record holds psi / 2 (the limit the deviation only approaches)."""
    record = solve_case(Case(40.0, 1.0, UNIT), ClassicalConfig(), {})
    assert record == {"kind": "limit", "deviation_deg": pytest.approx(20.0, abs=1e-12), "attained": False,
                      "success": False, "lengths_mm": None}


def test_an_nlp_record_keeps_no_multipliers():
    record = solve_case(CASE, ClassicalConfig(starts=1), {})
    assert record["attained"] is True and record["kind"] == "nlp"
    assert (record["starts"], record["successful_starts"]) == (1, 1)
    assert not {"lam_g", "lam_x", "x_opt"} & set(record["extra"])


class _FailingSolvers:
    """A solver cache whose solver ends every start unverified (what the record of a cell
    without a verified design must say; the solvers' own failures are tested in tests/solvers)."""

    def get(self, problem, name):
        return self

    def solve(self, x0, config, design):
        return DesignResult(solver="ipopt", objective="transmission", x=tuple(x0), fun=3.5, success=False,
                            converged=False, status="Maximum_Iterations_Exceeded", message="stopped", nit=3000,
                            nfev=1, wall_time_s=0.0, max_violation=0.25)


def test_a_cell_whose_starts_all_fail_has_no_deviation_and_counts_no_successful_start():
    record = solve_case(CASE, ClassicalConfig(starts=2), {"solvers": _FailingSolvers()})
    assert (record["attained"], record["deviation_deg"], record["starts"], record["successful_starts"]) == (
        False, None, 2, 0)


def _record(swing, q, stroke, deviation=None, attained=False, on_box=(), kind="nlp"):
    return {"case": {"swing_deg": swing, "time_ratio": q, "stroke": stroke}, "status": "ok",
            "result": {"kind": kind, "deviation_deg": deviation, "attained": attained,
                       "lengths_mm": [100.0, 30.0, 90.0, 70.0] if attained else None, "on_box": list(on_box),
                       "status": "solved" if attained else "failed"}}


def test_a_case_that_raised_is_an_error_and_the_records_after_it_still_count():
    failed = {"case": {"swing_deg": 40.0, "time_ratio": 1.2, "stroke": "with-crank"}, "status": "error",
              "error": "ValueError: boom"}
    summary = aggregate([failed, _record(50.0, 1.2, "with-crank", 12.5, True)],
                        ClassicalConfig(swings_deg=(40.0, 50.0), time_ratios=(1.2,)))
    assert summary["errors"] == ["swing40-q1.2000-with-crank"]
    assert [(c["swing_deg"], c["deviation_deg"]) for c in summary["cells"]] == [(50.0, 12.5)]


def test_cells_without_a_verified_design_are_listed_and_named():
    records = [_record(40.0, 1.2, "with-crank"), _record(40.0, 1.2, "against-crank"),
               _record(50.0, 1.2, "with-crank", 12.5, True)]
    summary = aggregate(records, ClassicalConfig(swings_deg=(40.0, 50.0), time_ratios=(1.2,)))
    assert ("2 cells without a verified crank-rocker: 40 deg / Q 1.2 / with-crank, 40 deg / Q 1.2 / against-crank"
            in summary["findings"])
    assert summary["unverified"] == ["swing40-q1.2000-with-crank", "swing40-q1.2000-against-crank"]


def test_the_table_marks_the_limit_and_a_value_on_the_box():
    """"*": the Q = 1 limit (not attained), in both families' rows; " (box)": a length on the box."""
    config = ClassicalConfig(swings_deg=(40.0,), time_ratios=(1.0, 1.2))
    records = [_record(40.0, 1.0, UNIT, 20.0, kind="limit"),
               _record(40.0, 1.2, FAMILIES[0], 12.344, True, on_box=("rocker",)),
               _record(40.0, 1.2, FAMILIES[1], 15.0, True)]
    rows, _ = table_rows(aggregate(records, config), config)
    assert [(r["family"], r["q0"], r["q1"]) for r in rows] == [("with the crank", "20.00*", "12.34 (box)"),
                                                               ("against the crank", "20.00*", "15.00")]


def test_the_published_example_s_caption_names_its_quoted_ground_and_swing():
    caption = example_caption(published_example(ClassicalConfig(starts=1)))
    assert caption.startswith("A published example of the classical problem: ground 120 mm, swing 80°, Q = 10/9.")
    assert caption.endswith("rocker turning with the crank.")


def test_a_grid_that_is_not_a_tuple_is_refused_showing_what_was_given():
    with pytest.raises(FieldError) as refused:
        check_grid("ClassicalConfig", "swings_deg", [40.0, 80.0], 0.0, 180.0, lo_open=True, hi_open=True)
    assert str(refused.value) == "ClassicalConfig.swings_deg = [40.0, 80.0]: expected 1..60 finite numbers"
    assert refused.value.for_option("--swings-deg") == "--swings-deg = [40.0, 80.0]: expected numbers"
