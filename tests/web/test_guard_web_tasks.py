"""The web app's worker tasks called in this process (the server runs them in its worker
processes, where a test of the app cannot see which code ran): the PDF a clinician prints,
read back from its figure's artists (the text, the drawn linkage, the torque curve); the
cohort upload's rows on a cohort device against the patient page's choice of hole; the
accommodation share against the study's own summary; the build pack's request of a cohort
device; and which wait of the worker pool ran out."""
import math

import numpy as np
import pytest

from ankle_design.web import tasks
from formulation.patient import Patient
from web_server import cli_json, patient_argv

WOMAN = {"height_m": 1.55, "mass_kg": 50, "sex": "female", "plantar_deg": 20, "dorsi_deg": 15,
         "strength_fraction": 0.5}
PAPER_MM = (280.0, 104.0, 235.0, 164.0)  # ground, crank, coupler, rocker: the paper's device (its Table 2)


@pytest.fixture
def pdf_page(monkeypatch):
    """``(pdf bytes, the figure drawn into it)`` of the patient PDF task for ``WOMAN``."""
    import studies.reporting.figures as figures

    made = []
    real = figures.new_figure

    def keep(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(figures, "new_figure", keep)
    data = tasks.patient_pdf({"values": WOMAN, "basis": {}}, {})
    assert len(made) == 1
    return data, made[0]


def _words(text: str) -> str:
    return " ".join(text.split())


def test_the_pdf_page_says_the_checks_numbers_with_their_units(pdf_page, capsys):
    from importlib import metadata

    import casadi

    data, fig = pdf_page
    assert data.startswith(b"%PDF")
    cli = cli_json(capsys, patient_argv(WOMAN))  # what `ankle-design patients --json` prints
    title, subtitle, body, footer = (t.get_text() for t in fig.texts)
    assert title == "Ankle-rehabilitation device: patient check"
    assert subtitle.startswith(f"ankle-rehab-design {metadata.version('ankle-rehab-design')}, ")
    assert f"casadi {casadi.__version__}, numpy {np.__version__}" in footer
    page = _words(body)
    assert ("Patient female, 1.55 m, 50 kg; ankle limits (measured): 20 deg plantar / 15 deg dorsi; strength "
            "fraction 0.5; healthy arm torque default for sex") in page
    assert "Device ground 280.00, crank 104.00, coupler 235.00, rocker 164.00 mm; foot plate window centre" in page
    assert f"F_E = {cli['load_n']:.2f} N at r_E = {cli['load_arm_mm']:.2f} mm" in page
    assert f"VERDICT {cli['verdict']['overall'].upper()}" in page
    margin = cli["available_arm_torque_nm"] / cli["hand_torque_nm"]  # the margin by hand: available / needed
    assert (f"Torque {cli['verdict']['torque']}: hand {cli['hand_torque_nm']:.3f} N m (crank "
            f"{cli['max_input_torque_nm']:.3f} N m) against {cli['available_arm_torque_nm']:.3f} N m available, "
            f"margin x{margin:.1f}") in page
    assert (f"Range {cli['verdict']['range']}: swing {cli['device_swing_deg']:.2f} deg in a 35.00 deg window; "
            f"margins {cli['plantar_margin_deg']:.2f} deg plantar") in page
    torque_axes = fig.axes[1]
    assert torque_axes.get_title() == (f"hand torque over the cycle: peak {cli['hand_torque_nm']:.3f} N m, "
                                       f"available {cli['available_arm_torque_nm']:.3f} N m")
    assert torque_axes.get_ylabel() == "hand torque (N m)" and torque_axes.get_xlim() == (0.0, 360.0)
    theta, hand = torque_axes.lines[0].get_data()
    assert theta[0] == 0.0 and theta[-1] < 360.0 and np.all(np.diff(theta) > 0)
    assert 0.97 * cli["hand_torque_nm"] <= np.abs(hand).max() <= cli["hand_torque_nm"] + 1e-12


def _rocker_direction_deg(line) -> float:
    (x2, y2), (x4, y4) = np.asarray(line.get_xydata())[[2, 3]]
    return math.degrees(math.atan2(y2 - y4, x2 - x4))


def test_the_pdf_draws_the_checked_linkage_at_both_ends_of_its_swing(pdf_page):
    _, fig = pdf_page
    ax = fig.axes[0]
    view = tasks.cycle(WOMAN, {})
    ends = {line.get_label(): line for line in ax.lines if line.get_label() in ("plantar end", "dorsi end")}
    assert set(ends) == {"plantar end", "dorsi end"}
    r1, r2, r3, r4 = PAPER_MM
    for line in ends.values():  # O2, A, B, O4: the links' lengths, the frame's O2 -> O4 the ground
        o2, a, b, o4 = np.asarray(line.get_xydata())
        assert [np.linalg.norm(a - o2), np.linalg.norm(b - a), np.linalg.norm(b - o4), np.linalg.norm(o4 - o2)] == \
            pytest.approx([r2, r3, r4, r1], abs=1e-3)
    swing = abs(_rocker_direction_deg(ends["plantar end"]) - _rocker_direction_deg(ends["dorsi end"]))
    assert swing == pytest.approx(view["swing"]["swing_deg"], abs=1.0)  # the 3 deg frames against the fine grid
    pin = [line for line in ax.lines if line.get_linestyle() == ":"]
    assert len(pin) == 1  # the crank pin's path: a circle of the crank's radius about O2
    x, y = pin[0].get_data()
    assert np.hypot(np.asarray(x), np.asarray(y)) == pytest.approx(r2, abs=1e-3)
    plates = [line for line in ax.lines if line.get_linewidth() == 6]
    assert len(plates) == 2
    foot_mm = view["foot"]["length_mm"]
    for plate, end in zip(plates, ("plantar end", "dorsi end")):  # along the rocker from O4, the foot's length
        start, tip = np.asarray(plate.get_xydata())
        assert start == pytest.approx(np.asarray(ends[end].get_xydata())[3])
        assert np.linalg.norm(tip - start) == pytest.approx(foot_mm)
        assert math.degrees(math.atan2(*(tip - start)[::-1])) == pytest.approx(_rocker_direction_deg(ends[end]))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["patient's window", "plantar end", "dorsi end"]
    renderer = fig.canvas.get_renderer()
    notes = {n.get_text(): n for n in ax.texts}
    o2, _, _, o4 = np.asarray(ends["plantar end"].get_xydata())
    for name, point in (("O2", o2), ("O4", o4)):  # each pivot's name just below it, centred on it
        px, py = ax.transData.transform(point)
        box = notes[name].get_window_extent(renderer)
        assert box.x0 < px < box.x1 and abs((box.x0 + box.x1) / 2 - px) < 1.0
        assert py - 12.0 < box.y1 < py
    for name, (i, k) in zip(("ground", "crank", "coupler", "rocker"), ((0, 3), (0, 1), (1, 2), (3, 2))):
        mid = (np.asarray(ends["plantar end"].get_xydata())[i] + np.asarray(ends["plantar end"].get_xydata())[k]) / 2
        assert notes[name].xy == pytest.approx(mid)


DEVICE = {"common_mm": {"ground": 284.74, "coupler": 300.0, "rocker": 155.89}, "cranks_mm": [50.0, 67.68, 86.44]}
PEOPLE = (("small", {"height_m": 1.55, "mass_kg": 50, "sex": "female", "plantar_deg": 20, "dorsi_deg": 15,
                     "strength_fraction": 0.5}),
          ("tall", {"height_m": 1.8, "mass_kg": 80, "sex": "male", "plantar_deg": 40, "dorsi_deg": 25,
                    "strength_fraction": 1.0}))


def test_a_cohort_on_a_cohort_device_uses_the_hole_the_patient_page_chooses():
    c = DEVICE["common_mm"]
    device = {"kind": "cohort", "name": "the cohort device",
              "settings_mm": [[c["ground"], k, c["coupler"], c["rocker"]] for k in DEVICE["cranks_mm"]]}
    patients = tuple((pid, Patient(height_m=p["height_m"], mass_kg=p["mass_kg"], sex=p["sex"],
                                   plantarflexion_deg=p["plantar_deg"], dorsiflexion_deg=p["dorsi_deg"],
                                   strength_fraction=p["strength_fraction"])) for pid, p in PEOPLE)
    got = tasks.cohort({"device": device, "patients": patients}, {})
    assert got["device"] == device
    for (pid, values), row in zip(PEOPLE, got["rows"]):
        page = tasks.cohort_device({"values": values, "common_mm": [c["ground"], c["coupler"], c["rocker"]],
                                    "cranks_mm": DEVICE["cranks_mm"]}, {})
        use = page["use"]
        assert row["id"] == pid and row["crank_hole"] == (None if use is None else use + 1)
        checked = page["settings"][use or 0]
        assert row["lengths_mm"] == pytest.approx(checked["lengths_mm"])
        assert row["verdict"] == checked["verdict"] and row["hand_torque_nm"] == pytest.approx(checked["hand_torque_nm"])
    assert got["summary"]["patients"] == 2
    for verdict in ("torque", "stress", "range", "fit", "overall"):
        assert got["summary"]["passed"][verdict] == sum(row["verdict"][verdict] == "pass" for row in got["rows"])


def test_the_accommodation_task_is_the_studys_summary(tmp_path):
    from ankle_design.web.population_share import accommodation_task, accommodation_values
    from studies.accommodation import AccommodationConfig, run, summary

    got = accommodation_task(accommodation_values({"design": list(PAPER_MM), "people": 120, "seed": 7}), {})
    cli = summary(run(AccommodationConfig(people=120, seed=7), tmp_path))  # what accommodation.json holds
    assert got["people"] == 120 and got["population"]["people"] == 120 and got["population"]["seed"] == 7
    for key in ("fitted", "share_fitted", "share_ci95", "by_verdict", "by_group", "left_out"):
        assert got[key] == cli[key], key
    assert got["share_fitted"] == pytest.approx(got["fitted"] / 120)


def test_the_build_request_of_a_cohort_device_carries_its_lengths_and_holes():
    from ankle_design.web.build_pack import build_request

    payload, field = build_request({**WOMAN, "cohort_device": DEVICE})
    c = DEVICE["common_mm"]
    assert field == "cohort_device"
    assert payload["common_mm"] == [c["ground"], c["coupler"], c["rocker"]]
    assert payload["cranks_mm"] == DEVICE["cranks_mm"] and payload["values"]["height_m"] == 1.55
    payload, field = build_request({**WOMAN, "design": list(PAPER_MM)})
    assert field == "design" and payload == {"values": {**payload["values"], "design": list(PAPER_MM)}}


def test_a_computation_past_its_time_limit_says_that_it_ran_over():
    """Of the pool's three waits (for a free worker, for a ready one, for the answer) the one
    that ran out is named: here the answer's (a redesign on 720 crank angles in 0.05 s)."""
    from ankle_design.web.workers import TimeLimitExceeded
    from web_server import shared_pool

    pool = shared_pool()
    for _ in range(pool.size):  # every worker ready (a replaced one may still be starting), none busy
        pool.run("patient", WOMAN, 120)
    with pytest.raises(TimeLimitExceeded, match="^the computation did not finish within the time limit$"):
        pool.run("patient", {**WOMAN, "redesign": True, "points": 720}, 0.05)
    assert pool.run("patient", WOMAN, 120)["verdict"]["overall"] == "fail"  # a fresh worker took its place
