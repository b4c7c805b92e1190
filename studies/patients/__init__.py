"""`ankle-design patients`: who can use a device, the device each patient needs.

Modes (exactly one):

* one patient, ``--height-m H --mass-kg M --sex female|male`` (ankle limits, strength
  fraction, arm torque optional): the device (``--design``, default the paper's) checked
  for them (:func:`formulation.patient.check_device`: hand torque against the available arm
  torque, factor of safety per link, the swing in the patient's window, a verdict per
  criterion and overall), as text or one JSON object (``--json``); with ``--redesign`` also
  the device designed for them;
* ``--cohort FILE --out DIR``: one row per patient of a CSV file (columns id, sex, height_m,
  mass_kg and optionally plantar_deg, dorsi_deg, strength_fraction) -> ``patients.csv``,
  ``patients.tex`` (LaTeX table) and ``patients.json``, run on the study engine in blocks of
  patients (:mod:`studies.patients.cohort`: records, resume, ``--jobs``, ``--scheduler``);
* ``--percentiles --out DIR``: the same for the NHANES 2021-2023 5th/50th/95th percentile
  women and men (formulation/data/percentiles.csv; the same percentile of height and mass);
* with ``--cohort`` or ``--percentiles``, ``--settings-deg D1 D2 ...`` (1..6 swings in (0, 180)
  deg) also designs one device for all of them (:mod:`studies.patients.device`,
  :mod:`solvers.multi_setting`): common ground, coupler and rocker, one crank hole per setting, the
  cohort's worst case (largest F_E r_E, smallest available hand torque) ->
  ``cohort_device.csv``, ``.tex`` and ``.json`` with the patients each setting suits;
* ``--sweep --out DIR``: heights x masses per sex (default 1.45-2.00 m x 40-150 kg), heat maps
  of the device's hand-torque margin, smallest factor of safety and verdict.

**Redesign.** The NLP of :mod:`formulation.problem` with objective ``torque`` (the peak
crank torque, so the hand torque, the chain being fixed), the patient's load (F_E, r_E) and
the target swing = total range x ``--safety-fraction`` (default 0.9), both NLP parameters:
one solver (``--solver``: :class:`solvers.sqp.SqpDesignSolver`, the fast path with IPOPT
behind it, or :class:`solvers.ipopt.IpoptDesignSolver`) is built per process and re-solved
per patient: once, from the design of the nearest patient of the same block already redesigned
(by target swing and load arm), else from the paper's design; from the paper's design when the
first start does not end verified, and from generated starts when neither does. Every returned design is
verified on the 0.01 deg grid (``success``); with ``window_centre`` mounting a swing of 0.9 of
the range leaves 5 % of it on each side. The rocker is kept at least as long as the load arm
r_E (``ProblemConfig.rocker_min_mm``, a bound): the foot's centre of mass stays on the rail.

Valid input: heights in [0.5, 2.6] m, masses in [10, 400] kg, ankle limits and their sum in
(0, 180) deg, strength fraction and safety fraction in (0, 1], arm torque in (0, 1000] N m,
strap preload in [0, 2000] N, ``--points`` (the NLP grid) in 8..3600, ``--grid`` (per axis
of the sweep) in 2..60, a cohort of at most 1 000 000 rows (held in memory, about 0.5 kB a
patient; the records and the outputs are streamed: :mod:`studies.patients.cohort`).

Exit codes: 0 done; 1 the run finished but a redesign (of the one patient, of any patient of
a cohort, of the percentiles or of the sweep) or the cohort device did not end verified, or
a block of patients raised (its traceback in its record); 2 bad input.

The package: this module is the subcommand (generated from :class:`PatientsRequest`, the
mode's patients checked, a mode executed and printed); ``request`` the request, whose fields
are the options and the ``--config`` file's keys, each value checked there once;
``cohort_file`` the patients of CSV rows and percentiles, ``rows`` one patient's check,
redesign and output row, ``cohort`` the cohort study on the engine, ``device`` the cohort
device, ``sweep`` the population sweep, ``section`` reproduce's patients section.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .. import engine
from ..command import EXECUTOR, Command, as_typed
from ..config import ConfigError
from ..validate import UsageError
from . import cohort as patient_cohort
from .cohort import CohortStudyConfig
from .cohort_file import percentile_cohort, read_cohort
from .device import design_cohort_device, write_cohort_device
from .request import MANY, MAX_SETTINGS, ONE_PATIENT_KEYS, PatientsRequest
from .rows import COHORT_CAPTION, public_json, device_text
from .section import reproduce_section
from .sweep import write_sweep

#: the subcommand (studies.cli), the section reproduce runs, the cohort readers, one patient's
#: request and row (the web app)
__all__ = ["COMMAND", "execute", "reproduce_section", "read_cohort", "percentile_cohort", "PatientsRequest",
           "one_patient", "one_patient_request", "cohort_config", "checked_patients", "ONE_PATIENT_KEYS",
           "MAX_SETTINGS"]


# --- prepare / execute -------------------------------------------------------------------------

def checked_patients(request: PatientsRequest, out) -> tuple:
    """The ``(id, Patient)`` pairs of the request's mode (none for a sweep: its grid is made
    as it runs), after the checks past the request's own: the one patient complete, ``--out``
    given exactly for the modes that write files, the cohort file read (every row checked)."""
    if request.mode == "one":
        if out is not None:
            raise UsageError(f"--out = {out!r}: only with --cohort, --percentiles or --sweep")
        missing = [o for o, v in (("--height-m", request.height_m), ("--mass-kg", request.mass_kg),
                                  ("--sex", request.sex)) if v is None]
        if missing:
            raise UsageError(f"{', '.join(missing)}: missing; one patient needs --height-m H --mass-kg M "
                             "--sex female|male (or use --cohort, --percentiles or --sweep)")
        return (("patient", request.patient),)
    if out is None:
        raise UsageError("--out: missing; --cohort, --percentiles and --sweep write files into --out DIR")
    if request.mode == "cohort":
        return tuple(read_cohort(request.cohort))
    return tuple(percentile_cohort()) if request.mode == "percentiles" else ()


def cohort_config(request: PatientsRequest, patients: tuple) -> CohortStudyConfig:
    """The cohort study of ``patients`` under the request's device, load and redesign."""
    return CohortStudyConfig(patients=patients, design_mm=request.design, model=request.model,
                             mounting=request.mounting, redesign=request.redesign,
                             safety_fraction=request.safety_fraction, points=request.points,
                             bounds_mm=request.bounds_mm, solver=request.solver,
                             block_size=request.cohort_block_size, jobs=request.jobs, scheduler=request.scheduler,
                             time_ratio_bounds=request.time_ratio_bounds)


def one_patient(request: PatientsRequest) -> dict:
    """The request's patient's row (the check and, with ``redesign``, the redesign) without its
    id: ``public_json`` of it is the object ``--json`` prints. It is the cohort's own block,
    solved in this process on the engine, nothing written (the same row as a cohort's
    patient); the redesign's solver is kept for the process's next call."""
    config = cohort_config(request, (("patient", request.patient),))
    block, result = engine.solve_here(patient_cohort.__name__, config)[0]
    rows = patient_cohort.block_rows(block, result, config)
    return {k: v for k, v in rows[0].items() if k != "id"}


def one_patient_request(values: dict) -> PatientsRequest:
    """The request of one patient from ``values``, a mapping of :data:`ONE_PATIENT_KEYS` (the
    fields a ``--config`` file sets for one patient), every other field at its default. A
    refusal is a ValueError carrying the line ``ankle-design patients`` prints for the same
    input given as options (another key: a ConfigError naming it and the valid ones). What
    the web app's requests give (ankle_design.web)."""
    unknown = [k for k in values if k not in ONE_PATIENT_KEYS]
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown key; valid keys: {', '.join(ONE_PATIENT_KEYS)}")
    try:
        request = PatientsRequest(**values)
    except ValueError as exc:
        raise UsageError(as_typed(exc, PatientsRequest, values)) from None
    if request.patient is None:
        raise UsageError("one patient: expected height_m, mass_kg and sex")
    return request


def _print_one(s: dict) -> None:
    p, v = s["patient"], s["verdict"]
    print(f"patient               {p['height_m']:g} m, {p['mass_kg']:g} kg, {p['sex']}, ankle "
          f"{p['plantarflexion_deg']:g} plantar / {p['dorsiflexion_deg']:g} dorsi deg, strength "
          f"{p['strength_fraction']:g}")
    print(f"device r1..r4         {' / '.join(f'{x:.2f}' for x in s['lengths_mm'])} mm, time ratio "
          f"{s['time_ratio']:.4f} (slow stroke: {s['slow_ankle_motion']})")
    print(f"load F_E              {s['load_n']:.2f} N at r_E = {s['load_arm_mm']:.1f} mm, down")
    print(f"torque                {s['max_input_torque_nm']:.3f} N m crank, {s['hand_torque_nm']:.3f} N m hand, "
          f"available {s['available_arm_torque_nm']:.1f} N m: margin x{s['torque_margin']:.1f}  [{v['torque']}]")
    print(f"stress                min factor of safety {s['min_factor_of_safety']:.1f} ({s['weakest_link']}), "
          f"required {s['required_factor_of_safety']:g}  [{v['stress']}]")
    side = f", past the {s['range_exceeded']} limit" if s["range_exceeded"] else ""
    fit = "on the rocker" if s["load_on_rocker"] else "BEYOND the rocker's end"
    print(f"range                 swing {s['device_swing_deg']:.2f} deg for a {s['patient_rom_deg']:g} deg window: "
          f"{s['plantar_reach_deg']:.2f} plantar / {s['dorsi_reach_deg']:.2f} dorsi{side}  [{v['range']}]")
    print(f"fit                   r_E = {s['load_arm_mm']:.1f} mm, rocker {s['lengths_mm'][3]:.1f} mm: {fit}  [{v['fit']}]")
    print(f"verdict               {v['overall']}")
    rd = s.get("redesign")
    if rd:
        ok = "verified" if rd["success"] else f"NOT verified ({rd['status']})"
        if rd["time_ratio"] is None:  # where a failed solve stopped: not a crank-rocker, no swing either
            shape = f"not a crank-rocker (target swing {rd['target_range_deg']:.4f} deg)"
        else:
            shape = (f"swing {rd['rocker_range_deg']:.4f} deg (target {rd['target_range_deg']:.4f}), time ratio "
                     f"{rd['time_ratio']:.4f}")
        print(f"redesign              {' / '.join(f'{x:.2f}' for x in rd['lengths_mm'])} mm, {shape}, {ok}")
        if rd["hand_torque_nm"] is not None:
            print(f"                      {rd['max_input_torque_nm']:.3f} N m crank, {rd['hand_torque_nm']:.3f} N m "
                  f"hand, verdict {rd['verdict']['overall']}")



def execute(args, prepared) -> int:
    """Run the checked request's mode (``prepared``: the request and its patients) and print."""
    request, patients = prepared
    out_dir = None if args.out is None else Path(args.out)
    if request.mode == "sweep":
        res = write_sweep(out_dir, request, progress=not args.no_progress)
        summary = {sex: {k: [float(np.nanmin(v)), float(np.nanmax(v))] if np.any(np.isfinite(v)) else None
                         for k, v in g.items() if k != "verdict"}
                   | {"all_pass": bool(np.all(g["verdict"] == 0))}
                   | ({"redesign_failed": int(np.sum(np.isnan(g["redesign_hand_torque_nm"])))}
                      if "redesign_hand_torque_nm" in g else {})
                   for sex, g in res["grids"].items()}
        if args.json:
            print(json.dumps({"files": [str(p) for p in res["paths"]], "summary": summary}))
        else:
            for sex, s in summary.items():
                print(f"{sex:7s} torque margin {s['torque_margin'][0]:.1f}..{s['torque_margin'][1]:.1f}, min factor "
                      f"of safety {s['min_factor_of_safety'][0]:.1f}..{s['min_factor_of_safety'][1]:.1f}, "
                      f"{'all pass' if s['all_pass'] else 'some fail'}")
            print(f"wrote {len(res['paths'])} files in {out_dir}")
        failed = sum(s.get("redesign_failed", 0) for s in summary.values())
        if failed:
            print(f"ankle-design patients: error: {failed} redesign{'s' if failed > 1 else ''} of the sweep did not "
                  f"end verified (empty cells of {out_dir / 'sweep.csv'})", file=sys.stderr)
        return 1 if failed else 0
    if request.mode == "one":
        s = one_patient(request)
        failed_redesign = "redesign" in s and not s["redesign"]["success"]
        if args.json:
            print(json.dumps(public_json(s)))
        else:
            _print_one(s)
        return 1 if failed_redesign else 0
    name = "patients" if request.mode == "cohort" else "percentiles"
    design = request.device
    caption = COHORT_CAPTION.format(device=device_text(design), fos=design.safety_factor)
    if request.mode == "percentiles":
        caption += (" Patients: NHANES 2021-2023 adults, the same percentile of height and mass (a convention, "
                    "not a joint percentile).")
    cohort = patient_cohort.run(cohort_config(request, patients), out_dir, progress=not args.no_progress)
    if cohort.reused_patients:
        print(f"ankle-design patients: reused the finished records of {cohort.reused_patients} of "
              f"{cohort.patients} patients in {out_dir / engine.RECORDS_DIR}", file=sys.stderr)
    paths, counts = patient_cohort.write_outputs(cohort, name, caption, request.redesign)
    failed_redesign = counts["failed_redesign"] > 0
    if args.json:
        patient_cohort.print_json_rows(cohort.rows())
    else:
        for i, r in enumerate(cohort.rows()):
            if i == patient_cohort.TEX_MAX_ROWS:
                print(f"... and {cohort.patients - i} more patients (every row in {paths[0]})")
                break
            print(f"{r['id']:14s} hand {r['hand_torque_nm']:.3f} N m (x{r['torque_margin']:.1f}), FoS "
                  f"{r['min_factor_of_safety']:.1f}, swing {r['device_swing_deg']:.1f}/{r['patient_rom_deg']:g} deg: "
                  f"{r['verdict']['overall']}")
        print(f"wrote {', '.join(str(p) for p in paths)}")
    if cohort.errors:
        return engine.report_errors("patients", cohort.errors, out_dir)
    failed_device = False
    if request.settings_deg:
        device = design_cohort_device(patients, request.settings_deg, request.model, design, request.points,
                                      request.bounds_mm, request.cohort_objective, request.mounting,
                                      out_dir=out_dir / "cohort_device", jobs=request.jobs,
                                      scheduler=request.scheduler, progress=not args.no_progress)
        dpaths = write_cohort_device(out_dir, device)
        failed_device = not device["success"]
        if not args.json:
            c = device["common_mm"]
            print(f"cohort device: ground {c['ground']:.2f}, coupler {c['coupler']:.2f}, rocker {c['rocker']:.2f} mm"
                  f" ({'verified' if device['success'] else 'NOT verified: ' + device['message']})")
            for st in device["settings"]:
                if st["rocker_range_deg"] is None or st["max_hand_torque_nm"] is None:  # a failed solve's
                    what = "not a crank-rocker"  # setting: no swing, no torque
                else:
                    what = f"swing {st['rocker_range_deg']:.4f} deg, hand {st['max_hand_torque_nm']:.3f} N m"
                print(f"  setting {st['target_range_deg']:g} deg: crank {st['crank_mm']:.2f} mm, {what}, suits "
                      f"{len(st['suits'])}/{len(patients)}")
            print(f"wrote {', '.join(str(p) for p in dpaths)}")
        if failed_device:
            print(f"ankle-design patients: error: the cohort device did not end verified (see {dpaths[2]})",
                  file=sys.stderr)
    if failed_redesign:
        print(f"ankle-design patients: error: a redesign did not end verified (see {paths[0]})", file=sys.stderr)
    return 1 if failed_redesign or failed_device else 0


COMMAND = Command(
    PatientsRequest, execute=execute, check=lambda request, args: checked_patients(request, args.out),
    out_help="output directory (with --cohort, --percentiles, --sweep)",
    json_help="print JSON (one object for one patient)",
    config_help=("TOML file whose keys are these options' names with underscores (height_m = 1.55, "
                 'sex = "female", settings_deg = [40, 60, 80], cohort = "c.csv", ...); options given here override '
                 "it (default: none)"),
    order=("--height-m", "--mass-kg", "--sex", "--plantar-deg", "--dorsi-deg", "--strength-fraction",
           "--arm-torque-nm", "--design", "--load-case", "--masses", "--strap-preload-n", "--mounting", "--redesign",
           "--solver", "--safety-fraction", "--bounds-mm", "--time-ratio-bounds", "--points", "--cohort",
           "--percentiles", "--sweep", "--heights-m", "--masses-kg", "--grid", "--out", "--block-size", EXECUTOR,
           "--no-progress", "--settings-deg", "--cohort-objective", "--json", "--config"),
    sections={"--out": MANY, EXECUTOR: MANY, "--no-progress": MANY})
prepare = COMMAND.prepare  # (PatientsRequest, its patients): every check, then the output directory
