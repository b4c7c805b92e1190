"""The cohort study's rows and its device's bookkeeping where each rule binds, against values
written out by hand: which side of the window a device exceeds, every CSV column filled (the
paper's device's time ratio, 1.095 in the paper's section 6), the suit of a patient as the
device check says it, the weakest patient by hand torque (not by name) and the starts' record."""
from __future__ import annotations

import pytest

from formulation.design import Design
from formulation.patient import LoadModel, Patient, check_device
from studies.patients.device import best_start, suits, worst_case
from studies.patients.rows import _exceeded, check_rows, csv_columns, flat_row


@pytest.mark.parametrize("plantar, dorsi, says", [
    (0.5, 3.0, None),  # a margin under a degree is still inside the window
    (0.0, 0.0, None),  # on the window's edge: not exceeded
    (-0.5, 3.0, "plantarflexion"),
    (2.0, -0.1, "dorsiflexion"),
    (-1.0, -2.0, "plantarflexion and dorsiflexion"),
])
def test_a_side_is_exceeded_only_by_a_negative_margin(plantar, dorsi, says):
    assert _exceeded(plantar, dorsi) == says


def test_every_csv_column_has_its_value_in_the_row_and_the_time_ratio_is_the_paper_s():
    """A patient whose window (20 + 10 deg) is narrower than the device's 80 deg swing: the
    device exceeds it on both sides, and the row says so in its own column."""
    s = check_rows([Patient(1.70, 70.0, "male", 20.0, 10.0)])[0]
    s = {**s, "id": "p1"}
    row = flat_row(s)
    assert set(csv_columns(False)) <= set(row)
    assert csv_columns(False)[-1] == "time_ratio"
    assert row["time_ratio"] == pytest.approx(1.095, abs=5e-4)
    assert row["range_exceeded"] == "plantarflexion and dorsiflexion"


def test_suits_says_what_the_device_check_says():
    design = Design()
    patient = Patient(1.75, 75.0, "male")
    chk = check_device(patient, design, LoadModel(), "window_centre", 3600)
    got = suits(patient, design.lengths.as_mm(), design, LoadModel(), "window_centre")
    assert got == {"suits": chk.verdict["range"] == "pass" and chk.verdict["torque"] == "pass",
                   "range": chk.verdict["range"], "torque": chk.verdict["torque"],
                   "hand_torque_nm": pytest.approx(chk.hand_torque_nm, rel=1e-12),
                   "available_arm_torque_nm": pytest.approx(chk.available_arm_torque_nm, rel=1e-12)}


def test_the_weakest_patient_is_the_one_with_the_least_hand_torque_whatever_the_names():
    strong = Patient(1.75, 75.0, "male")  # 71 N m (the paper's, men)
    weak = Patient(1.75, 75.0, "male", strength_fraction=0.4)  # 0.4 x 71 = 28.4 N m
    got = worst_case([("a-strong", strong), ("b-weak", weak)], LoadModel())
    assert got["capacity_patient"] == "b-weak"
    assert got["hand_capacity_nm"] == pytest.approx(0.4 * 71.0)


def test_the_best_start_is_the_least_verified_objective_and_records_every_start():
    starts = [{"success": True, "fun": 2.0, "max_violation": 0.0, "extra": {}},
              {"success": False, "fun": 1.0, "max_violation": 0.3, "extra": {}},
              {"success": True, "fun": 1.5, "max_violation": 0.0, "extra": {"k": 1}}]
    best = best_start(starts)
    assert best["fun"] == 1.5
    assert best["extra"] == {"k": 1, "starts": 3, "successful_starts": 2, "start_funs": [2.0, None, 1.5]}
