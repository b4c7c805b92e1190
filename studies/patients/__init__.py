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

The package: this module is the subcommand (prepare the input, execute a mode, print);
``arguments`` its options and TOML file, ``cohort_file`` the patients from options, CSV rows
and percentiles, ``rows`` one patient's check, redesign and output row, ``cohort`` the cohort
study on the engine, ``device`` the cohort device, ``sweep`` the population sweep, ``section``
reproduce's patients section.
"""
from __future__ import annotations

import dataclasses
import functools
import json
import sys
from pathlib import Path

import numpy as np

from formulation.design import Design, LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.patient import HEIGHT_RANGE_M, MASS_RANGE_KG, LoadModel
from formulation.problem import MAX_POINTS, ProblemConfig

from .. import engine
from . import cohort as patient_cohort
from .arguments import (MAX_BLOCK_SIZE, MAX_GRID, MAX_SETTINGS, ONE_PATIENT_KEYS, add_arguments, apply_config,
                        checked_values)
from .cohort import CohortStudyConfig
from .cohort_file import OPTIONS, make_patient, patient_from_args, percentile_cohort, read_cohort
from .device import design_cohort_device, write_cohort_device
from .rows import COHORT_CAPTION, public_json, device_text
from .section import reproduce_section
from .sweep import write_sweep
from ..validate import UsageError, check_count, check_range, check_time_ratio, naming, prepare_out_dir

#: the subcommand's entry points (studies.cli), the section reproduce runs, the cohort readers, one patient
#: from a mapping of options (the web app)
__all__ = ["add_arguments", "prepare", "execute", "main", "reproduce_section", "read_cohort", "percentile_cohort",
           "one_patient", "one_patient_options", "ONE_PATIENT_KEYS"]


# --- prepare / execute -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Prepared:
    mode: str  # "one", "cohort", "percentiles", "sweep"
    design: Design
    model: LoadModel
    patients: tuple = ()  # (id, Patient)
    out_dir: Path | None = None
    settings_deg: tuple = ()  # the cohort device's swing settings (none: no cohort device)


def _design(args) -> Design:
    with naming("--design"):
        lengths = require_crank_rocker(LinkLengths.from_mm(*args.design))
    return Design(lengths=lengths)


def _check_sweep_axis(option: str, pair, lo: float, hi: float, unit: str) -> tuple[float, float]:
    for v in pair:
        check_range(option, v, lo, hi, unit)
    if not pair[0] < pair[1]:
        raise UsageError(f"{option} = {pair[0]:g} {pair[1]:g} {unit}: expected LO < HI, both in [{lo:g}, {hi:g}] {unit}")
    return tuple(pair)


def prepare(args) -> Prepared:
    """Every check of the input; the output directory last."""
    apply_config(args)
    check_count("--points", args.points, 8, MAX_POINTS, "crank angles of the NLP grid")
    check_count("--grid", args.grid, 2, MAX_GRID, "sweep points per axis")
    if args.block_size is not None:
        check_count("--block-size", args.block_size, 1, MAX_BLOCK_SIZE, "patients per record")
    if args.jobs is not None:
        check_count("--jobs", args.jobs, 1, 256, "local processes")
    engine.check_scheduler(args)
    with naming("--bounds-mm"):
        ProblemConfig(objective="torque", points=args.points, lower_mm=args.bounds_mm[0], upper_mm=args.bounds_mm[1])
    check_range("--safety-fraction", args.safety_fraction, 0.0, 1.0, "", lo_open=True,
                why="target swing = (P + D) * S")
    if args.time_ratio_bounds is not None:
        check_time_ratio("--time-ratio-bounds", args.time_ratio_bounds)
        if not args.redesign:
            raise UsageError("--time-ratio-bounds: only with --redesign (it bounds the designed device's time ratio)")
    with naming("--strap-preload-n"):
        model = LoadModel(case=args.load_case, masses=args.masses, strap_preload_n=args.strap_preload_n)
    design = _design(args)
    settings = _settings(args)
    many = args.cohort is not None or args.percentiles or args.sweep
    if not many:
        if args.out is not None:
            raise UsageError(f"--out = {args.out!r}: only with --cohort, --percentiles or --sweep")
        patient = patient_from_args(args)
        return Prepared("one", design, model, (("patient", patient),))
    given = [o for o, v in (("--height-m", args.height_m), ("--mass-kg", args.mass_kg), ("--sex", args.sex))
             if v is not None]
    if given:
        raise UsageError(f"{', '.join(given)}: one-patient options, not with --cohort, --percentiles or --sweep")
    if args.out is None:
        raise UsageError("--out: missing; --cohort, --percentiles and --sweep write files into --out DIR")
    if args.sweep:
        _check_sweep_axis("--heights-m", args.heights_m, *HEIGHT_RANGE_M, "m")
        _check_sweep_axis("--masses-kg", args.masses_kg, *MASS_RANGE_KG, "kg")
        base = {"plantarflexion_deg": args.plantar_deg, "dorsiflexion_deg": args.dorsi_deg,
                "strength_fraction": args.strength_fraction, "arm_torque_nm": args.arm_torque_nm}
        make_patient({"height_m": 1.7, "mass_kg": 70.0, "sex": "male", **base}, lambda f: OPTIONS.get(f, "patient"))
        patients, mode = (), "sweep"
        if settings:
            raise UsageError("--settings-deg: not with --sweep (the cohort device needs --cohort or --percentiles)")
    elif args.cohort is not None:
        patients, mode = tuple(read_cohort(args.cohort)), "cohort"
    else:
        patients, mode = tuple(percentile_cohort()), "percentiles"
    out = prepare_out_dir(args.out)
    return Prepared(mode, design, model, patients, out, settings)


def _settings(args) -> tuple:
    if args.settings_deg is None:
        return ()
    if not 1 <= len(args.settings_deg) <= MAX_SETTINGS:
        raise UsageError(f"--settings-deg: {len(args.settings_deg)} values; expected 1..{MAX_SETTINGS} swings, deg")
    for v in args.settings_deg:
        if not 0.0 < v < 180.0:
            raise UsageError(f"--settings-deg = {v!r} deg: expected a finite swing in (0, 180) deg")
    if len(set(args.settings_deg)) != len(args.settings_deg):
        raise UsageError(f"--settings-deg = {' '.join(f'{v:g}' for v in args.settings_deg)}: a setting repeats; "
                         "expected distinct swings")
    if args.cohort is None and not args.percentiles:
        raise UsageError("--settings-deg: only with --cohort or --percentiles (one device for the patients of a "
                         "cohort)")
    return tuple(args.settings_deg)


def cohort_config(args, prepared: Prepared) -> CohortStudyConfig:
    """The cohort study of the checked options (one patient: a cohort of one)."""
    return CohortStudyConfig(patients=prepared.patients, design_mm=tuple(float(v) for v in args.design),
                             model=prepared.model, mounting=args.mounting, redesign=bool(args.redesign),
                             safety_fraction=args.safety_fraction, points=args.points,
                             bounds_mm=tuple(args.bounds_mm), solver=args.solver,
                             block_size=args.block_size or (patient_cohort.BLOCK_SIZE if args.redesign
                                                            else patient_cohort.CHECK_BLOCK_SIZE),
                             jobs=args.jobs, scheduler=args.scheduler,
                             time_ratio_bounds=args.time_ratio_bounds and tuple(args.time_ratio_bounds))


def one_patient(args, prepared: Prepared) -> dict:
    """One patient's row (the check and, with ``--redesign``, the redesign) without its id:
    ``public_json`` of it is the object ``--json`` prints. It is the cohort's own block,
    solved in this process on the engine, nothing written (the same row as a cohort's
    patient); the redesign's solver is kept for the process's next call."""
    config = cohort_config(args, prepared)
    block, result = engine.solve_here(patient_cohort.__name__, config)[0]
    rows = patient_cohort.block_rows(block, result, config)
    return {k: v for k, v in rows[0].items() if k != "id"}


@functools.cache
def _parser():
    from ..cli import build_parser

    return build_parser("patients")


def one_patient_options(values: dict) -> tuple:
    """``(args, Prepared)`` of one patient from ``values``, a mapping of option names with
    underscores (:data:`ONE_PATIENT_KEYS`: the keys a ``--config`` file uses), every other
    option at its default, checked as the command line checks them: a ValueError
    (UsageError, ConfigError, DesignError) carries the message ``ankle-design patients``
    prints for the same input. What the web app's requests give (ankle_design.web)."""
    args = _parser().parse_args(["patients"])
    args._argv = []
    for key, value in checked_values(args, values, ONE_PATIENT_KEYS).items():
        setattr(args, key, value)
    prepared = prepare(args)
    if prepared.mode != "one":
        raise UsageError("one patient: expected height_m, mass_kg and sex")
    return args, prepared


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



def execute(args, prepared: Prepared) -> int:
    if prepared.mode == "sweep":
        res = write_sweep(prepared.out_dir, prepared.design, prepared.model, args)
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
            print(f"wrote {len(res['paths'])} files in {prepared.out_dir}")
        failed = sum(s.get("redesign_failed", 0) for s in summary.values())
        if failed:
            print(f"ankle-design patients: error: {failed} redesign{'s' if failed > 1 else ''} of the sweep did not "
                  f"end verified (empty cells of {prepared.out_dir / 'sweep.csv'})", file=sys.stderr)
        return 1 if failed else 0
    if prepared.mode == "one":
        s = one_patient(args, prepared)
        failed_redesign = "redesign" in s and not s["redesign"]["success"]
        if args.json:
            print(json.dumps(public_json(s)))
        else:
            _print_one(s)
        return 1 if failed_redesign else 0
    name = "patients" if prepared.mode == "cohort" else "percentiles"
    caption = COHORT_CAPTION.format(device=device_text(prepared.design), fos=prepared.design.safety_factor)
    if prepared.mode == "percentiles":
        caption += (" Patients: NHANES 2021-2023 adults, the same percentile of height and mass (a convention, "
                    "not a joint percentile).")
    cohort = patient_cohort.run(cohort_config(args, prepared), prepared.out_dir, progress=not args.no_progress)
    if cohort.reused_patients:
        print(f"ankle-design patients: reused the finished records of {cohort.reused_patients} of "
              f"{cohort.patients} patients in {prepared.out_dir / engine.RECORDS_DIR}", file=sys.stderr)
    paths, counts = patient_cohort.write_outputs(cohort, name, caption, bool(args.redesign))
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
        return engine.report_errors("patients", cohort.errors, prepared.out_dir)
    failed_device = False
    if prepared.settings_deg:
        device = design_cohort_device(prepared.patients, prepared.settings_deg, prepared.model, prepared.design,
                                      args.points, args.bounds_mm, args.cohort_objective, args.mounting,
                                      out_dir=prepared.out_dir / "cohort_device", jobs=args.jobs,
                                      scheduler=args.scheduler, progress=not args.no_progress)
        dpaths = write_cohort_device(prepared.out_dir, device)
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
                      f"{len(st['suits'])}/{len(prepared.patients)}")
            print(f"wrote {', '.join(str(p) for p in dpaths)}")
        if failed_device:
            print(f"ankle-design patients: error: the cohort device did not end verified (see {dpaths[2]})",
                  file=sys.stderr)
    if failed_redesign:
        print(f"ankle-design patients: error: a redesign did not end verified (see {paths[0]})", file=sys.stderr)
    return 1 if failed_redesign or failed_device else 0
