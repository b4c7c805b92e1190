"""The classical study (studies/classical/) and the published example, against an
independent computation, never against the NLP itself: the textbook construction scanned
densely along its one free parameter for each swing, time ratio and family
(tests/classical_scan.py), the dead-centre closed forms typed apart from the model
(tests/independent.py), and the published example's quoted numbers.

Tolerances: a quoted number within half a unit of its last quoted digit (46.7 mm to
+-0.05 mm, 116 mm to +-0.5 mm, 73.9 mm and 37.7 deg to +-0.05); the study against the scan to
1e-6 deg (the scan's zooms pin its optimum to about 1e-12 deg; the NLP's to its 1e-9
tolerance), lengths to 0.01 mm of a 100 mm ground.
"""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import independent
from classical_scan import best_of_family
from formulation.time_ratio import dead_centre_family
from studies.classical import FAMILIES, ClassicalConfig, plan, run_study
from studies.classical.outputs import PUBLISHED_EXAMPLE, aggregate, published_example, write_outputs
from studies.cli import main

QUOTED_TOLERANCE = {"crank_mm": 0.05, "coupler_mm": 0.5, "rocker_mm": 0.05, "least_transmission_deg": 0.05}
SWINGS, RATIOS = (45.0, 110.0), (1.0, 1.15, 1.5)


def _scan_example():
    best = best_of_family(PUBLISHED_EXAMPLE["swing_deg"], PUBLISHED_EXAMPLE["time_ratio"], "with-crank")
    mm = PUBLISHED_EXAMPLE["ground_mm"] * best["lengths"]
    return {"crank_mm": mm[1], "coupler_mm": mm[2], "rocker_mm": mm[3],
            "least_transmission_deg": 90.0 - best["deviation_deg"]}


def test_the_scan_reproduces_the_published_example():
    """The reference first: the construction's best member is the quoted optimum."""
    scan = _scan_example()
    for key, tol in QUOTED_TOLERANCE.items():
        assert scan[key] == pytest.approx(PUBLISHED_EXAMPLE[key], abs=tol), key
    other = best_of_family(80.0, 10 / 9, "against-crank")
    assert 90.0 - other["deviation_deg"] < scan["least_transmission_deg"] - 5  # the other family is far worse


def test_the_nlp_reproduces_the_published_example():
    example = published_example(ClassicalConfig())
    assert example["family"] == "with-crank"
    scan = _scan_example()
    for key, tol in QUOTED_TOLERANCE.items():
        assert example["ours"][key] == pytest.approx(PUBLISHED_EXAMPLE[key], abs=tol), key
        assert example["ours"][key] == pytest.approx(scan[key], abs=1e-4), key
    mm = (PUBLISHED_EXAMPLE["ground_mm"], example["ours"]["crank_mm"], example["ours"]["coupler_mm"],
          example["ours"]["rocker_mm"])
    assert independent.time_ratio(*mm) == pytest.approx(10 / 9, abs=1e-7)
    assert math.degrees(independent.rocker_range_rad(*mm)) == pytest.approx(80.0, abs=1e-6)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("classical")
    config = ClassicalConfig(swings_deg=SWINGS, time_ratios=RATIOS, jobs=1)
    return config, out, run_study(config, out)


def test_every_cell_is_the_scans_optimum_and_the_families_are_kept_apart(study):
    config, _, outcome = study
    summary = aggregate(outcome.records, config)
    assert not summary["errors"] and len(summary["cells"]) == len(plan(config)) == 2 * (1 + 2 * 2)
    for cell in summary["cells"]:
        swing, q, stroke = cell["swing_deg"], cell["time_ratio"], cell["stroke"]
        if q == 1.0:
            assert stroke == "neither" and not cell["attained"]
            assert cell["deviation_deg"] == pytest.approx(swing / 2, abs=1e-12)
            continue
        scan = best_of_family(swing, q, stroke)
        if scan is None:  # no crank-rocker of this family: the study must not find one either
            assert cell["deviation_deg"] is None and not cell["attained"], cell
            continue
        assert cell["attained"] and not cell["on_box"], cell
        assert cell["deviation_deg"] == pytest.approx(scan["deviation_deg"], abs=1e-6), cell
        assert np.allclose(cell["lengths_mm"], config.ground_mm * scan["lengths"], atol=0.01), cell
        assert cell["slow_stroke_found"] == stroke and cell["time_ratio_found"] == pytest.approx(q, abs=1e-7)
    missing = {(c["swing_deg"], c["time_ratio"], c["stroke"]) for c in summary["cells"] if c["deviation_deg"] is None}
    assert missing == {(110.0, 1.5, "against-crank")}  # the scan's one empty cell of this grid
    assert best_of_family(110.0, 1.5, "against-crank") is None


def test_a_rerun_reuses_every_record(study):
    config, out, first = study
    again = run_study(config, out)
    assert again.ran == 0 and again.reused == len(first.records)
    assert aggregate(again.records, config)["cells"] == aggregate(first.records, config)["cells"]


def test_outputs_hold_the_cells(study, tmp_path):
    config, _, outcome = study
    summary = write_outputs(aggregate(outcome.records, config), config, tmp_path)
    tex = (tmp_path / "classical.tex").read_text()
    for cell in summary["cells"]:
        if cell["deviation_deg"] is not None:
            assert f"{cell['deviation_deg']:.2f}" in tex
    assert "with the crank" in tex and "against the crank" in tex and "Q = 1.15" in tex
    rows = list(csv.DictReader((tmp_path / "cases.csv").open()))
    assert len(rows) == len(summary["cells"])
    for ext in ("png", "pdf"):
        assert (tmp_path / f"classical_chart.{ext}").stat().st_size > 1000


def test_the_command_runs_and_resumes(tmp_path, capsys):
    out = tmp_path / "c"
    argv = ["classical", "--swings-deg", "60", "--time-ratios", "1", "1.3", "--out", str(out), "--jobs", "1",
            "--no-progress"]
    assert main(argv) == 0
    first = capsys.readouterr().out
    assert "3 cases (3 run, 0 reused)" in first and "with the crank is the better one in 1 of the 1" in first
    assert main(argv) == 0
    assert "3 cases (0 run, 3 reused)" in capsys.readouterr().out


@pytest.mark.parametrize("swing, q", [(30.0, 1.05), (80.0, 10 / 9), (120.0, 1.4)])
def test_the_family_construction_gives_crank_rockers_of_the_swing_time_ratio_and_stroke(swing, q):
    for family in FAMILIES:
        members = dead_centre_family(math.radians(swing), q, family, 64)
        assert len(members) or (swing, q, family) == (120.0, 1.4, "against-crank")
        for r in members:
            assert math.degrees(independent.rocker_range_rad(*r)) == pytest.approx(swing, abs=1e-8)
            alpha = independent.time_ratio_angle_rad(*r)
            assert independent.time_ratio(*r) == pytest.approx(q, abs=1e-8)
            assert (alpha > 0) == (family == "with-crank")
            r1, r2, r3, r4 = r  # the crank turns fully: the three rotation conditions, typed here
            assert r2 == min(r) and min(r3 + r4 - r1 - r2, r1 + r4 - r2 - r3, r1 + r3 - r2 - r4) > 0



@pytest.mark.parametrize("kwargs, config_says, option_says", [
    ({}, "each must be < 90", "expected values in (0, 90)"),
    ({"unit": "mm"}, "each must be < 90 mm", "expected values in (0, 90) mm"),
    ({"unit": "mm", "meaning": "a length"}, "each must be < 90 mm", "expected values in (0, 90) mm (a length)"),
])
def test_the_grid_check_words_its_range_with_the_unit_and_meaning_it_is_given(kwargs, config_says, option_says):
    """The wording comes from the caller: an open upper end is not taken to mean degrees."""
    from studies.classical import check_grid
    from studies.validate import FieldError

    with pytest.raises(FieldError) as refused:
        check_grid("Grid", "angles", (90.0,), 0.0, 90.0, lo_open=True, hi_open=True, **kwargs)
    assert str(refused.value) == f"Grid.angles = (90.0,): {config_says}"
    assert refused.value.for_option("--angles") == f"--angles = 90: {option_says}"
    with pytest.raises(FieldError) as closed:  # a closed grid with a unit: the unit, no other meaning
        check_grid("Grid", "ratios", (0.5,), 1.0, 5.0, lo_open=False, **kwargs)
    assert closed.value.for_option("--ratios") == "--ratios = 0.5: " + option_says.replace("(0, 90)", "[1, 5]")
