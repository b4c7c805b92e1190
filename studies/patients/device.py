"""One device for a cohort: `ankle-design patients --cohort FILE --settings-deg ...`.

The cohort device (:mod:`solvers.multi_setting`) has common ground, coupler and rocker and one crank
hole per swing setting. Every setting is designed against the cohort's worst case: the load
of the patient with the largest moment F_E r_E (the crank torque scales with it; that
patient's F_E and r_E also load the stress rows) and the smallest available hand torque
(healthy arm torque x strength fraction) of the cohort. The rocker is kept at least as long
as the cohort's longest load arm r_E, so every foot sits on the rail.

A setting *suits* a patient when :func:`formulation.patient.check_device` passes both the
range (its swing inside the patient's window, ``--mounting``) and the torque criterion (the
hand torque at that patient's own load within their capacity), the rules of the per-patient
table of :mod:`studies.patients.rows`.

A study on the engine (:mod:`studies.engine`): one case per start of the device's NLP
(:meth:`solvers.multi_setting.MultiSettingSolver.starts`, the paper's design then Sobol points), each
solved and verified on its own, so that the starts run on ``--jobs`` processes or a Dask
cluster and a run killed part way keeps the finished starts (records under
``<out>/cohort_device/records``). :func:`aggregate` takes the best verified start (the
smallest objective; with none verified, the smallest fine-grid violation), as
:meth:`~solvers.multi_setting.MultiSettingSolver.solve_multistart` does, and
:func:`with_patients` checks it for every patient. The workers get only the worst case,
never the patients.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

from formulation.design import Design, ExternalLoad, LinkLengths
from formulation.patient import LoadModel, Patient, check_device, patient_load
from formulation.problem import ProblemConfig
from formulation.time_ratio import stroke_times_mm

from .. import engine
from solvers.atomic import write_text
from ..engine.provenance import config_digest
from ..reporting.latex import write_table
from .rows import public_json, write_rows_csv

COHORT_STARTS = 4
CHECK_POINTS = 3600
COHORT_OBJECTIVES = ("torque", "compact")


def worst_case(patients, model: LoadModel) -> dict:
    """The cohort's worst case: the patient with the largest F_E r_E, the smallest
    available hand torque, the longest load arm."""
    loads = {pid: patient_load(p, model) for pid, p in patients}
    heaviest = max(loads, key=lambda pid: loads[pid].force_n * loads[pid].arm_m)
    weakest = min(patients, key=lambda item: item[1].available_arm_torque_nm)
    return {"load_patient": heaviest, "load": loads[heaviest],
            "load_moment_nm": loads[heaviest].force_n * loads[heaviest].arm_m,
            "capacity_patient": weakest[0], "hand_capacity_nm": weakest[1].available_arm_torque_nm,
            "longest_arm_mm": 1000.0 * max(ld.arm_m for ld in loads.values())}


def suits(patient: Patient, lengths_mm, base: Design, model: LoadModel, mounting: str) -> dict:
    """Does the device ``lengths_mm`` suit ``patient`` (range and torque criteria)?"""
    chk = check_device(patient, dataclasses.replace(base, lengths=LinkLengths.from_mm(*lengths_mm)), model,
                       mounting, CHECK_POINTS)
    v = chk.verdict
    return {"suits": v["range"] == "pass" and v["torque"] == "pass", "range": v["range"], "torque": v["torque"],
            "hand_torque_nm": chk.hand_torque_nm, "available_arm_torque_nm": chk.available_arm_torque_nm}


def setting_to_use(settings) -> int | None:
    """Which crank hole of a cohort device to use for one patient: of the settings whose
    check (:func:`formulation.patient.check_device`) passes every criterion (torque, stress,
    range and fit: the setting a person will turn, not only the range and torque that
    :func:`suits` asks), the one with the largest swing, the most of the patient's window it
    exercises; None when no setting passes. ``settings``: ``(swing_deg, verdict)`` pairs, one
    per hole in order; returns the index of the hole."""
    passing = [(swing, i) for i, (swing, verdict) in enumerate(settings) if verdict["overall"] == "pass"]
    return max(passing)[1] if passing else None


@dataclass(frozen=True)
class DeviceConfig(engine.RunsOnExecutor):
    """The cohort device's NLP: the settings, the cohort's worst case (:func:`worst_case`,
    JSON data) and the problem; ``jobs`` and ``scheduler`` say where its starts run."""

    settings_deg: tuple
    worst: dict
    base: Design
    points: int
    bounds_mm: tuple
    objective: str = "torque"
    n_starts: int = COHORT_STARTS
    seed: int = 0
    jobs: int | None = 1
    scheduler: str | None = None


    def problem(self) -> ProblemConfig:
        return ProblemConfig(objective=self.objective, points=self.points, lower_mm=self.bounds_mm[0],
                             upper_mm=self.bounds_mm[1],
                             rocker_min_mm=min(self.worst["longest_arm_mm"], self.bounds_mm[1]))

    def design(self) -> Design:
        """The base device under the worst case's load."""
        return dataclasses.replace(self.base, load=ExternalLoad(**self.worst["load"]))


@dataclass(frozen=True)
class DeviceStart:
    index: int

    @property
    def name(self) -> str:
        return f"start-{self.index:03d}"


def plan(config: DeviceConfig) -> list[DeviceStart]:
    return [DeviceStart(i) for i in range(config.n_starts)]


#: Every field of the config is part of a record's settings key but where the starts run
#: (:data:`~studies.engine.provenance.WHERE_CASES_RUN`).
NOT_IN_SETTINGS_KEY = ()


def settings_key(config: DeviceConfig) -> str:
    return config_digest(config, NOT_IN_SETTINGS_KEY)


def _solver(config: DeviceConfig, cache: dict):
    from solvers.multi_setting import MultiSettingSolver

    key = ("cohort-device", config.problem(), len(config.settings_deg))
    if key not in cache:
        cache[key] = MultiSettingSolver(config.problem(), len(config.settings_deg))
    return cache[key]


def solve_case(case: DeviceStart, config: DeviceConfig, cache: dict) -> dict:
    """One start of the device's NLP, solved and checked on the fine grid."""
    solver = _solver(config, cache)
    x0 = solver.starts(list(config.settings_deg), config.n_starts, config.seed)[case.index]
    res = solver.solve(x0, list(config.settings_deg), config.design(), config.worst["hand_capacity_nm"],
                       seed=config.seed)
    return res.to_dict()


def _violation(result: dict) -> float:
    v = result["max_violation"]
    return math.inf if v is None or not math.isfinite(v) else v


def best_start(results) -> dict:
    """The best verified start's result (smallest objective), or with none verified the one
    with the smallest fine-grid violation; with the starts' counts in its ``extra``."""
    results = list(results)
    ok = [r for r in results if r["success"]]
    best = min(ok, key=lambda r: r["fun"]) if ok else min(results, key=_violation)
    return {**best, "extra": {**best["extra"], "starts": len(results), "successful_starts": len(ok),
                              "start_funs": [r["fun"] if r["success"] else None for r in results]}}


def aggregate(records, config: DeviceConfig) -> dict:
    """The cohort device from its starts' records (plan order): the best start
    (:func:`best_start`) and each setting's time ratio, JSON-ready. Who each setting suits
    is :func:`with_patients`'s: the patients are in neither the config nor the records (the
    workers get only the worst case)."""
    res = best_start(r["result"] for r in records)
    settings = [{**s, "time_ratio": stroke_times_mm(s["lengths_mm"])["time_ratio"]} for s in res["settings"]]
    return {"success": bool(res["success"]), "status": res["status"], "message": res["message"],
            "objective": config.objective, "settings_deg": [float(v) for v in config.settings_deg],
            "common_mm": dict(zip(("ground", "coupler", "rocker"), res["common_mm"])),
            "cranks_mm": list(res["cranks_mm"]), "fun": res["fun"], "max_hand_torque_nm": res["max_hand_torque_nm"],
            "max_violation": res["max_violation"], "verify_tolerance": res["verify_tolerance"],
            "starts": res["extra"]["starts"], "successful_starts": res["extra"]["successful_starts"],
            "worst_case": config.worst, "points": config.points, "bounds_mm": list(config.bounds_mm),
            "settings": settings}


def with_patients(device: dict, patients, base: Design, model: LoadModel, mounting: str) -> dict:
    """``device`` (:func:`aggregate`) with the ``mounting`` and, per setting, who it suits
    (:func:`suits`): ``suits`` the ids, ``patients`` each one's check. A setting whose lengths
    are not all finite numbers, or not a crank-rocker (a failed solve, reported by its
    violation), suits no one."""
    settings = []
    for s in device["settings"]:
        fits = {}
        if all(v is not None and math.isfinite(v) for v in s["lengths_mm"]):
            try:
                fits = {pid: suits(p, s["lengths_mm"], base, model, mounting) for pid, p in patients}
            except ValueError:  # not a crank-rocker
                fits = {}
        settings.append({**s, "suits": [pid for pid, f in fits.items() if f["suits"]], "patients": fits})
    return {**{k: v for k, v in device.items() if k != "settings"}, "mounting": mounting, "settings": settings}


def device_config(patients, settings_deg, model: LoadModel, base: Design, points: int, bounds_mm,
                  objective: str = "torque", n_starts: int = COHORT_STARTS, jobs: int | None = 1,
                  scheduler: str | None = None) -> DeviceConfig:
    wc = worst_case(patients, model)
    worst = {k: (dataclasses.asdict(v) if k == "load" else v) for k, v in wc.items()}
    return DeviceConfig(tuple(float(v) for v in settings_deg), worst, base, points, tuple(bounds_mm), objective,
                        n_starts, jobs=jobs, scheduler=scheduler)


def design_cohort_device(patients, settings_deg, model: LoadModel, base: Design, points: int, bounds_mm,
                         objective: str = "torque", mounting: str = "window_centre", n_starts: int = COHORT_STARTS,
                         out_dir=None, jobs: int | None = 1, scheduler: str | None = None,
                         progress: bool = False) -> dict:
    """The cohort device and who each setting suits, JSON-ready. With ``out_dir``, its starts
    are cases on the engine (records under ``out_dir``, reused by a rerun); without, they
    are solved in this process."""
    config = device_config(patients, settings_deg, model, base, points, bounds_mm, objective, n_starts, jobs,
                           scheduler)
    if out_dir is None:  # in this process, nothing written; a start that raises raises here
        records = engine.run(__name__, config).records
    else:
        records = engine.run(__name__, config, out_dir, config.executor, progress=progress).records
        failed = [r for r in records if r["status"] != "ok"]
        if failed:
            raise RuntimeError(f"cohort device: {len(failed)} start(s) raised ({failed[0]['name']}: "
                               f"{failed[0]['error']}); tracebacks in {Path(out_dir) / engine.RECORDS_DIR}/")
    return with_patients(aggregate(records, config), patients, config.base, model, mounting)


TABLE_COLUMNS = [("target_range_deg", "Setting (°)"), ("crank_mm", "Crank r2 (mm)"),
                 ("rocker_range_deg", "Swing (°)"), ("gamma_min_deg", "γ min (°)"), ("gamma_max_deg", "γ max (°)"),
                 ("max_hand_torque_nm", "Peak hand torque (N m)"), ("max_violation", "Max. violation"),
                 ("suits", "Suits")]
TABLE_FORMATS = {"target_range_deg": ".0f", "crank_mm": ".2f", "rocker_range_deg": ".4f", "gamma_min_deg": ".1f",
                 "gamma_max_deg": ".1f", "max_hand_torque_nm": ".3f", "max_violation": ".1e"}


def setting_rows(device: dict) -> list[dict]:
    c = device["common_mm"]
    return [{"target_range_deg": s["target_range_deg"], "ground_mm": c["ground"], "crank_mm": s["crank_mm"],
             "coupler_mm": c["coupler"], "rocker_mm": c["rocker"], "rocker_range_deg": s["rocker_range_deg"],
             "gamma_min_deg": s["transmission_angle_extremes_deg"][0],
             "gamma_max_deg": s["transmission_angle_extremes_deg"][1],
             "max_input_torque_nm": s["max_input_torque_nm"], "max_hand_torque_nm": s["max_hand_torque_nm"],
             "hand_capacity_nm": s["hand_capacity_nm"], "max_violation": s["max_violation"],
             "verified": s["verified"], "suits": " ".join(s["suits"]) or "none",
             "time_ratio": s["time_ratio"]} for s in device["settings"]]


def write_cohort_device(out: Path, device: dict, name: str = "cohort_device") -> list[Path]:
    rows = setting_rows(device)
    c, wc = device["common_mm"], device["worst_case"]
    caption = (f"One device for the cohort: ground {c['ground']:.2f}, coupler {c['coupler']:.2f}, rocker "
               f"{c['rocker']:.2f} mm and one crank hole per swing setting (objective {device['objective']}), "
               f"designed for the worst case: the load of {wc['load_patient']} (F_E r_E = "
               f"{wc['load_moment_nm']:.2f} N m) against the hand torque of {wc['capacity_patient']} "
               f"({wc['hand_capacity_nm']:.1f} N m). Each setting verified on the 0.01° grid "
               f"({'all verified' if device['success'] else 'NOT all verified'}); Suits: the patients whose "
               "window holds the swing and whose arm turns it.")
    return [write_rows_csv(out / f"{name}.csv", rows, rows[0].keys()),
            write_table(rows, TABLE_COLUMNS, out / f"{name}.tex", caption, f"tab:{name}", TABLE_FORMATS),
            write_text(out / f"{name}.json", json.dumps(public_json(device), indent=1) + "\n")]
