"""One patient's row of the patient studies: the device checked for them, the device
designed for them, and the row as the CSV file, the JSON file and the LaTeX table hold it.

:func:`check_summary` is the one-patient JSON object of ``ankle-design patients --json``;
:func:`redesign` the device designed for a patient (objective torque, the target swing their
ankle window allows); :func:`flat_row` the row of ``patients.csv``. The one-patient command,
the cohort on the engine (:mod:`studies.patients.cohort`) and the percentile and sweep studies
all make their rows here, so a number means the same in every output.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from formulation.design import Design, LinkLengths
from formulation.device_check import FIT_TOLERANCE_M, device_response, peaks, population_check
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.patient import (MOUNTINGS, LoadModel, Patient, PatientCheck, PatientError, check_device, design_for,
                                 population_loads, target_swing_deg)
from formulation.stress import LINKS
from formulation.time_ratio import stroke_times, stroke_times_mm

from ..reporting.csv_tables import write_csv
from solvers.json_data import jsonable

CHECK_POINTS = 3600  # crank angles of the check (0.1 deg)
REDESIGN_STARTS = 4
# The paper's box is 100-300 mm; a swing of 0.9 x 35 deg needs a crank shorter than 100 mm
# (r2 = 100, r4 = 300 mm swings about 39 deg), so the patient redesign lowers the floor.
REDESIGN_BOUNDS_MM = (50.0, 300.0)


def redesign(patient: Patient, solver, model: LoadModel, safety_fraction: float = 0.9,
             base: Design | None = None, mounting: str = "window_centre", near_mm=None) -> dict:
    """The device designed for ``patient`` (module docstring) as a JSON-ready dict.

    One solve where one suffices: from ``near_mm``, the design of the nearest patient already
    redesigned (a cohort's neighbour in :func:`redesign_order`), its lengths alone (a
    neighbour's multipliers belong to another problem and would pass its optimum for this
    one's: solvers/nlpsol.py), else from the paper's design; from the paper's design when the
    neighbour's start does not end verified, and from generated starts when neither does."""
    from solvers.multistart import best_of_starts

    design = design_for(patient, base, model)
    config = dataclasses.replace(solver.config, target_range_deg=target_swing_deg(patient, safety_fraction),
                                 rocker_min_mm=min(1000.0 * design.load.arm_m, solver.config.upper_mm))
    for start in ([] if near_mm is None else [tuple(near_mm)]) + [PAPER_LENGTHS_MM]:
        res = solver.solve(start, config=config, design=design)
        if res.success:
            break
    if not res.success:
        res = best_of_starts(solver, config, design, n_starts=REDESIGN_STARTS)
    times = stroke_times_mm(res.x)
    out = {"success": bool(res.success), "status": res.status, "message": res.message,
           "target_range_deg": config.target_range_deg, "lengths_mm": [float(v) for v in res.x],
           "rocker_range_deg": res.rocker_range_deg, "max_violation": res.max_violation,
           "max_input_torque_nm": None, "hand_torque_nm": None, "verdict": None,
           "time_ratio": times["time_ratio"], "slow_ankle_motion": times["slow_ankle_motion"]}
    try:
        lengths = require_crank_rocker(LinkLengths.from_mm(*res.x))
    except ValueError:
        return out | {"_result": res}
    chk = check_device(patient, dataclasses.replace(base or Design(), lengths=lengths), model, mounting, CHECK_POINTS)
    out.update(max_input_torque_nm=chk.max_input_torque_nm, hand_torque_nm=chk.hand_torque_nm,
               torque_margin=chk.torque_margin, min_factor_of_safety=chk.min_factor_of_safety,
               verdict=chk.verdict)
    return out | {"_result": res}


def redesign_order(patients, model: LoadModel, safety_fraction: float = 0.9) -> list[int]:
    """The order in which a block's patients are redesigned: by target swing, then by load arm
    (the two numbers the optimum depends on besides the load's size, which only scales the
    torque), so that each starts from a neighbour's design (:func:`redesign`)."""
    patients = list(patients)
    if not patients:
        return []
    _, arm = _loads(patients, model)
    swings = [target_swing_deg(p, safety_fraction) for p in patients]
    return np.lexsort((arm, swings)).tolist()


def check_summary(check: PatientCheck) -> dict:
    """The one-patient JSON object (without ``redesign``)."""
    p, rc = check.patient, check.range
    times = stroke_times(*check.design.lengths.as_array())
    return {
        "patient": dataclasses.asdict(p),
        "lengths_mm": check.design.lengths.as_mm(),
        "load_n": check.design.load.force_n,
        "load_arm_mm": 1000.0 * check.design.load.arm_m,
        "max_input_torque_nm": check.max_input_torque_nm,
        "hand_torque_nm": check.hand_torque_nm,
        "available_arm_torque_nm": check.available_arm_torque_nm,
        "torque_margin": check.torque_margin,
        "max_stress_mpa": {k: v / 1e6 for k, v in check.max_stress_pa.items()},
        "factor_of_safety": check.factor_of_safety,
        "min_factor_of_safety": check.min_factor_of_safety,
        "required_factor_of_safety": check.design.safety_factor,
        "weakest_link": check.weakest_link,
        "device_swing_deg": rc.swing_deg,
        "patient_rom_deg": p.rom_deg,
        "mid_swing_ankle_deg": rc.centre_deg,
        "plantar_reach_deg": rc.plantar_reach_deg,
        "dorsi_reach_deg": rc.dorsi_reach_deg,
        "plantar_margin_deg": rc.plantar_margin_deg,
        "dorsi_margin_deg": rc.dorsi_margin_deg,
        "range_exceeded": rc.exceeded,
        "load_on_rocker": check.load_on_rocker,
        "verdict": check.verdict,
        **{k: times[k] for k in ("time_ratio", "slow_ankle_motion")},
    }



PATIENT_FIELDS = tuple(f.name for f in dataclasses.fields(Patient))


def _exceeded(plantar_margin: float, dorsi_margin: float) -> str | None:
    sides = [s for s, m in (("plantarflexion", plantar_margin), ("dorsiflexion", dorsi_margin)) if m < 0]
    return " and ".join(sides) or None


def _loads(patients, model: LoadModel):
    return population_loads([p.sex for p in patients], [p.mass_kg for p in patients], [p.height_m for p in patients],
                            model)


def check_peaks(patients, design: Design | None = None, model: LoadModel = LoadModel(),
                points: int = CHECK_POINTS) -> dict:
    """Per patient the peaks of the check (:data:`formulation.device_check.PEAKS` -> list):
    what :func:`check_rows` makes every other field of."""
    force, arm = _loads(patients, model)
    return {k: v.tolist() for k, v in peaks(device_response(design or Design(), points), force, arm).items()}


def check_rows(patients, design: Design | None = None, model: LoadModel = LoadModel(),
               mounting: str = "window_centre", points: int = CHECK_POINTS, given_peaks=None) -> list[dict]:
    """``[check_summary(check_device(p, design, model, mounting, points)) for p in patients]``
    from one population check (:func:`formulation.device_check.population_check`; its peaks
    ``given_peaks`` when :func:`check_peaks` gave them before): the same rows, field for
    field, without a check object per patient."""
    design = design or Design()
    if mounting not in MOUNTINGS:
        raise PatientError(f"mounting = {mounting!r}: expected one of {', '.join(MOUNTINGS)}")
    patients = list(patients)
    if not patients:
        return []
    force, arm = _loads(patients, model)
    available = [p.available_arm_torque_nm for p in patients]
    c = population_check(device_response(design, points), force, arm, [p.plantarflexion_deg for p in patients],
                         [p.dorsiflexion_deg for p in patients], available, mounting, given_peaks=given_peaks)
    swing = device_response(design, points).swing_deg
    times = stroke_times(*design.lengths.as_array())
    cols = {k: c[k].tolist() for k in ("max_input_torque_nm", "hand_torque_nm", "torque_margin", "min_factor_of_safety",
                                       "weakest_link", "centre_deg", "plantar_reach_deg", "dorsi_reach_deg",
                                       "plantar_margin_deg", "dorsi_margin_deg")}
    stress = {k: c[f"stress_{k}"].tolist() for k in LINKS}
    fos = {k: c["factor_of_safety"][k].tolist() for k in LINKS}
    verdict = {k: v.tolist() for k, v in c["verdict"].items()}
    fits = (arm <= design.lengths.rocker_m + FIT_TOLERANCE_M).tolist()
    force, arm = force.tolist(), arm.tolist()
    rows = []
    for i, p in enumerate(patients):
        rows.append({
            "patient": {name: getattr(p, name) for name in PATIENT_FIELDS},
            "lengths_mm": design.lengths.as_mm(),
            "load_n": force[i],
            "load_arm_mm": 1000.0 * arm[i],
            "max_input_torque_nm": cols["max_input_torque_nm"][i],
            "hand_torque_nm": cols["hand_torque_nm"][i],
            "available_arm_torque_nm": available[i],
            "torque_margin": cols["torque_margin"][i],
            "max_stress_mpa": {k: stress[k][i] / 1e6 for k in LINKS},
            "factor_of_safety": {k: fos[k][i] for k in LINKS},
            "min_factor_of_safety": cols["min_factor_of_safety"][i],
            "required_factor_of_safety": design.safety_factor,
            "weakest_link": LINKS[cols["weakest_link"][i]],
            "device_swing_deg": swing,
            "patient_rom_deg": p.rom_deg,
            "mid_swing_ankle_deg": cols["centre_deg"][i],
            "plantar_reach_deg": cols["plantar_reach_deg"][i],
            "dorsi_reach_deg": cols["dorsi_reach_deg"][i],
            "plantar_margin_deg": cols["plantar_margin_deg"][i],
            "dorsi_margin_deg": cols["dorsi_margin_deg"][i],
            "range_exceeded": _exceeded(cols["plantar_margin_deg"][i], cols["dorsi_margin_deg"][i]),
            "load_on_rocker": fits[i],
            "verdict": {k: "pass" if verdict[k][i] else "fail" for k in verdict},
            "time_ratio": times["time_ratio"], "slow_ankle_motion": times["slow_ankle_motion"],
        })
    return rows


def public_json(obj):
    """JSON data of ``obj`` without its underscore keys (:func:`studies.reporting.report.jsonable`)."""
    return jsonable(obj, private=False)



CSV_COLUMNS = ("id", "sex", "height_m", "mass_kg", "plantar_deg", "dorsi_deg", "strength_fraction", "load_n",
               "load_arm_mm", "max_input_torque_nm", "hand_torque_nm", "available_arm_torque_nm", "torque_margin",
               "min_factor_of_safety", "weakest_link", "device_swing_deg", "patient_rom_deg", "plantar_margin_deg",
               "dorsi_margin_deg", "range_exceeded", "verdict_torque", "verdict_stress", "verdict_range",
               "verdict_fit", "verdict_overall")
REDESIGN_COLUMNS = ("redesign_success", "redesign_r1_mm", "redesign_r2_mm", "redesign_r3_mm", "redesign_r4_mm",
                    "redesign_rocker_range_deg", "redesign_max_input_torque_nm", "redesign_hand_torque_nm",
                    "redesign_verdict")


def csv_columns(redesigned: bool) -> tuple:
    """The columns of a patients CSV: the check's, the redesign's, then each device's time
    ratio (last, so that the columns before keep their places)."""
    if redesigned:
        return CSV_COLUMNS + REDESIGN_COLUMNS + ("time_ratio", "redesign_time_ratio")
    return CSV_COLUMNS + ("time_ratio",)


def flat_row(s: dict) -> dict:
    p = s["patient"]
    row = {"id": s["id"], "sex": p["sex"], "height_m": p["height_m"], "mass_kg": p["mass_kg"],
           "plantar_deg": p["plantarflexion_deg"], "dorsi_deg": p["dorsiflexion_deg"],
           "strength_fraction": p["strength_fraction"],
           **{k: s[k] for k in CSV_COLUMNS + ("time_ratio",) if k in s}, "range_exceeded": s["range_exceeded"] or "",
           **{f"verdict_{k}": v for k, v in s["verdict"].items()}}
    rd = s.get("redesign")
    if rd:
        row.update({"redesign_success": rd["success"], "redesign_rocker_range_deg": rd["rocker_range_deg"],
                    "redesign_max_input_torque_nm": rd["max_input_torque_nm"],
                    "redesign_hand_torque_nm": rd["hand_torque_nm"],
                    "redesign_verdict": (rd["verdict"] or {}).get("overall", ""),
                    "redesign_time_ratio": rd["time_ratio"]})
        row.update({f"redesign_r{i + 1}_mm": v for i, v in enumerate(rd["lengths_mm"])})
    return row


def write_rows_csv(path: Path, rows: list[dict], columns) -> Path:
    return write_csv(path, rows, columns)


TEX_COLUMNS = [("id", "Patient"), ("height_m", "Height (m)"), ("mass_kg", "Mass (kg)"), ("load_n", "F_E (N)"),
               ("load_arm_mm", "r_E (mm)"), ("hand_torque_nm", "Hand torque (N m)"),
               ("available_arm_torque_nm", "Available (N m)"), ("torque_margin", "Torque margin"),
               ("min_factor_of_safety", "Min. FoS"), ("patient_rom_deg", "ROM (°)"),
               ("verdict_overall", "Verdict")]
TEX_FORMATS = {"height_m": ".3f", "mass_kg": ".1f", "load_n": ".1f", "load_arm_mm": ".1f", "hand_torque_nm": ".3f",
               "available_arm_torque_nm": ".1f", "torque_margin": ".1f", "min_factor_of_safety": ".1f",
               "patient_rom_deg": ".0f", "redesign_hand_torque_nm": ".3f", "redesign_rocker_range_deg": ".2f"}


def write_table_tex(path: Path, flat: list[dict], caption: str, label: str, redesigned: bool) -> Path:
    from ..reporting.latex import write_table

    columns = list(TEX_COLUMNS)
    if redesigned:
        columns += [("redesign_rocker_range_deg", "Redesign swing (°)"),
                    ("redesign_hand_torque_nm", "Redesign hand torque (N m)")]
    keys = {k for k, _ in columns}
    return write_table(flat, columns, path, caption, label, {k: v for k, v in TEX_FORMATS.items() if k in keys})


COHORT_CAPTION = ("The device {device} checked for each patient: leg load F_E at r_E from O4, the peak hand "
                  "torque through the 11:33 chain against the available arm torque (margin = available / "
                  "needed), the smallest factor of safety of the links (required {fos:g}), the patient's ankle "
                  "range of motion and the overall verdict (torque, stress and range of motion).")


def device_text(design: Design) -> str:
    return " / ".join(f"{v:g}" for v in design.lengths.as_mm()) + " mm"


# --- the population sweep ----------------------------------------------------------------------
