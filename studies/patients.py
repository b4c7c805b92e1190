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
  patients (:mod:`studies.patient_cohort`: records, resume, ``--jobs``, ``--scheduler``);
* ``--percentiles --out DIR``: the same for the NHANES 2021-2023 5th/50th/95th percentile
  women and men (formulation/data/percentiles.csv; the same percentile of height and mass);
* with ``--cohort`` or ``--percentiles``, ``--settings-deg D1 D2 ...`` (1..6 swings in (0, 180)
  deg) also designs one device for all of them (:mod:`studies.cohort_device`,
  :mod:`solvers.cohort`): common ground, coupler and rocker, one crank hole per setting, the
  cohort's worst case (largest F_E r_E, smallest available hand torque) ->
  ``cohort_device.csv``, ``.tex`` and ``.json`` with the patients each setting suits;
* ``--sweep --out DIR``: heights x masses per sex (default 1.45-2.00 m x 40-150 kg), heat maps
  of the device's hand-torque margin, smallest factor of safety and verdict.

**Redesign.** The NLP of :mod:`formulation.problem` with objective ``torque`` (the peak
crank torque, so the hand torque, the chain being fixed), the patient's load (F_E, r_E) and
the target swing = total range x ``--safety-fraction`` (default 0.9), both NLP parameters:
one solver (``--solver``: :class:`solvers.sqp.SqpDesignSolver`, the fast path with IPOPT
behind it, or :class:`solvers.ipopt.IpoptDesignSolver`) is built per process and re-solved
per patient (warm-started from the previous patient of the same block in a cohort). It starts from the paper's design and,
if that start does not end verified, from generated starts. Every returned design is
verified on the 0.01 deg grid (``success``); with ``window_centre`` mounting a swing of 0.9 of
the range leaves 5 % of it on each side. The rocker is kept at least as long as the load arm
r_E (``ProblemConfig.rocker_min_mm``, a bound): the foot's centre of mass stays on the rail.

Valid input: heights in [0.5, 2.6] m, masses in [10, 400] kg, ankle limits and their sum in
(0, 180) deg, strength fraction and safety fraction in (0, 1], arm torque in (0, 1000] N m,
strap preload in [0, 2000] N, ``--points`` (the NLP grid) in 8..3600, ``--grid`` (per axis
of the sweep) in 2..60, a cohort of at most 1 000 000 rows (held in memory, about 0.45 kB a
patient; the records and the outputs are streamed: :mod:`studies.patient_cohort`).
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import sys
from pathlib import Path

import numpy as np

from formulation.design import Design, LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.patient import (ANKLE_RANGE_DEG, HEIGHT_RANGE_M, LOAD_CASES, MASS_RANGE_KG, MASS_TABLES,
                                 MOUNTINGS, SEXES, LoadModel, Patient, PatientError, check_device,
                                 percentile_table)
from formulation.problem import MAX_POINTS, ProblemConfig

from . import engine, patient_cohort
from .patient_cohort import BLOCK_SIZE, CohortStudyConfig
from .patient_rows import (CHECK_POINTS, COHORT_CAPTION, PAPER_LENGTHS_MM, TEX_COLUMNS, TEX_FORMATS, _jsonable,
                           check_summary, device_text, flat_row, redesign, write_rows_csv)
from .cohort_device import TABLE_COLUMNS as COHORT_TABLE_COLUMNS
from .cohort_device import TABLE_FORMATS as COHORT_TABLE_FORMATS
from .cohort_device import COHORT_OBJECTIVES, design_cohort_device, setting_rows, write_cohort_device
from .validate import UsageError, check_count, check_range, finite_float, naming, prepare_out_dir

# The patients are held in memory (about 0.45 kB each: 44 MB for 100 000, BENCHMARKS.md); the
# records and the outputs are streamed
MAX_COHORT_ROWS = 1_000_000
MAX_GRID = 60
MAX_SETTINGS = 6  # crank holes of the cohort device (solvers.cohort.MAX_SETTINGS)
DEFAULT_HEIGHTS_M = (1.45, 2.00)
DEFAULT_MASSES_KG = (40.0, 150.0)
# progressive therapy for the percentile patients' 80 deg window, the last kept at 0.9 of it
REPRODUCE_SETTINGS_DEG = (40.0, 55.0, 72.0)
# The paper's box is 100-300 mm; a swing of 0.9 x 35 deg needs a crank shorter than 100 mm
# (r2 = 100, r4 = 300 mm swings about 39 deg), so the patient redesign lowers the floor.
REDESIGN_BOUNDS_MM = (50.0, 300.0)
REDESIGN_SOLVERS = ("sqp", "ipopt")
MAX_BLOCK_SIZE = 100_000

# Patient field -> command-line option / cohort CSV column
OPTIONS = {"height_m": "--height-m", "mass_kg": "--mass-kg", "sex": "--sex",
           "plantarflexion_deg": "--plantar-deg", "dorsiflexion_deg": "--dorsi-deg",
           "strength_fraction": "--strength-fraction", "arm_torque_nm": "--arm-torque-nm"}
COLUMNS = {"id": None, "sex": "sex", "height_m": "height_m", "mass_kg": "mass_kg",
           "plantar_deg": "plantarflexion_deg", "dorsi_deg": "dorsiflexion_deg",
           "strength_fraction": "strength_fraction"}
REQUIRED_COLUMNS = ("id", "sex", "height_m", "mass_kg")
FIELD_COLUMNS = {f: c for c, f in COLUMNS.items() if f}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("one patient")
    g.add_argument("--height-m", type=finite_float, metavar="H",
                   help=f"stature, m, in [{HEIGHT_RANGE_M[0]:g}, {HEIGHT_RANGE_M[1]:g}]")
    g.add_argument("--mass-kg", type=finite_float, metavar="M",
                   help=f"body mass, kg, in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}]")
    g.add_argument("--sex", choices=SEXES, help="sets the segment data and the default arm torque")
    g.add_argument("--plantar-deg", type=finite_float, default=50.0, metavar="P",
                   help="plantarflexion limit from neutral, deg, in (0, 180) (default: %(default)s, the paper's)")
    g.add_argument("--dorsi-deg", type=finite_float, default=30.0, metavar="D",
                   help="dorsiflexion limit from neutral, deg, in (0, 180); P + D < 180 (default: %(default)s)")
    g.add_argument("--strength-fraction", type=finite_float, default=1.0, metavar="F",
                   help="fraction of the healthy arm torque available, in (0, 1] (a paretic arm: often "
                        "0.4-0.8) (default: %(default)s)")
    g.add_argument("--arm-torque-nm", type=finite_float, default=None, metavar="NM",
                   help="healthy arm torque at the hand, N m, in (0, 1000] (default: the paper's 71 for men, "
                        "33 for women)")
    d = parser.add_argument_group("device and load")
    d.add_argument("--design", nargs=4, type=finite_float, default=list(PAPER_LENGTHS_MM),
                   metavar=("R1", "R2", "R3", "R4"),
                   help="the device's link lengths, mm, a crank-rocker (default: the paper's %(default)s)")
    d.add_argument("--load-case", choices=LOAD_CASES, default="foot_shank",
                   help="what rests on the rail (default: %(default)s, the paper's leg weight)")
    d.add_argument("--masses", choices=MASS_TABLES, default="winter",
                   help="segment mass fractions: Winter (both sexes) or de Leva 1996 (per sex) "
                        "(default: %(default)s)")
    d.add_argument("--strap-preload-n", type=finite_float, default=0.0, metavar="N",
                   help="extra downward force at the foot, N, in [0, 2000] (default: %(default)s)")
    d.add_argument("--mounting", choices=MOUNTINGS, default="window_centre",
                   help="where the swing sits in the patient's window: its middle at the window's middle "
                        "(the foot plate set per patient) or at neutral (default: %(default)s)")
    r = parser.add_argument_group("redesign")
    r.add_argument("--redesign", action="store_true",
                   help="also design a device for the patient(s) (--solver, IPOPT behind SQP)")
    r.add_argument("--solver", choices=REDESIGN_SOLVERS, default="sqp",
                   help="the redesign's NLP solver: sqp (the fast path, IPOPT when it fails) or ipopt "
                        "(default: %(default)s)")
    r.add_argument("--safety-fraction", type=finite_float, default=0.9, metavar="S",
                   help="target swing = (P + D) * S, S in (0, 1] (default: %(default)s)")
    r.add_argument("--bounds-mm", nargs=2, type=finite_float, default=list(REDESIGN_BOUNDS_MM), metavar=("LO", "HI"),
                   help="link-length box of the redesign, mm, in (0, 2000] (default: %(default)s; the paper's "
                        "100 mm floor cannot swing less than about 39 deg with links up to 300 mm)")
    r.add_argument("--points", type=int, default=360,
                   help=f"crank angles of the NLP grid, 8..{MAX_POINTS} (default: %(default)s)")
    m = parser.add_argument_group("many patients")
    mode = m.add_mutually_exclusive_group()
    mode.add_argument("--cohort", metavar="FILE", help="a CSV file of patients (columns: id, sex, height_m, "
                      "mass_kg; optional plantar_deg, dorsi_deg, strength_fraction)")
    mode.add_argument("--percentiles", action="store_true",
                      help="the NHANES 2021-2023 5th/50th/95th percentile women and men")
    mode.add_argument("--sweep", action="store_true", help="heights x masses per sex: heat maps")
    m.add_argument("--heights-m", nargs=2, type=finite_float, default=list(DEFAULT_HEIGHTS_M), metavar=("LO", "HI"),
                   help="sweep heights, m (default: %(default)s)")
    m.add_argument("--masses-kg", nargs=2, type=finite_float, default=list(DEFAULT_MASSES_KG), metavar=("LO", "HI"),
                   help="sweep masses, kg (default: %(default)s)")
    m.add_argument("--grid", type=int, default=12, help=f"sweep points per axis, 2..{MAX_GRID} (default: %(default)s)")
    m.add_argument("--out", metavar="DIR", help="output directory (with --cohort, --percentiles, --sweep)")
    m.add_argument("--block-size", type=int, default=BLOCK_SIZE, metavar="K",
                   help=f"patients per record of --cohort / --percentiles, 1..{MAX_BLOCK_SIZE}: a killed run "
                        "loses at most the blocks in progress (default: %(default)s)")
    engine.add_executor_arguments(m)
    m.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    c = parser.add_argument_group("one device for the cohort (with --cohort or --percentiles)")
    c.add_argument("--settings-deg", nargs="+", type=finite_float, default=None, metavar="D",
                   help=f"design one device with a crank hole per swing setting, deg, each in (0, 180), at most "
                        f"{MAX_SETTINGS} (e.g. 40 60 80): cohort_device.csv/.tex/.json in --out")
    c.add_argument("--cohort-objective", choices=COHORT_OBJECTIVES, default="torque",
                   help="the cohort device's objective: the worst setting's peak hand torque, or the compact "
                        "sum r1 + r3 + r4 + mean crank (default: %(default)s)")
    parser.add_argument("--json", action="store_true", help="print JSON (one object for one patient)")
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="TOML file whose keys are these options' names with underscores (height_m = 1.55, "
                        'sex = "female", settings_deg = [40, 60, 80], cohort = "c.csv", ...); options given '
                        "here override it (default: none)")
    # what --config may set: every option but --config and --json, with its type
    parser.set_defaults(_config_options={a.dest: a for a in parser._actions
                                         if a.option_strings and a.dest not in ("help", "config", "json")})


def _config_value(key: str, value, action):
    """``value`` from the TOML file for the option ``action``, or ConfigError naming ``key``."""
    from .config import ConfigError

    def one(v):
        if action.choices is not None:
            if v not in action.choices:
                raise ConfigError(f"{key} = {v!r}: expected one of {list(action.choices)}")
            return v
        if action.type is finite_float:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{key} = {v!r}: expected a finite number")
            return float(v)
        if action.type is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise ConfigError(f"{key} = {v!r}: expected a whole number")
            return v
        if not isinstance(v, str):
            raise ConfigError(f"{key} = {v!r}: expected a string")
        return v

    if isinstance(action, argparse._StoreTrueAction):
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r}: expected true or false")
        return value
    if action.nargs is None:
        return one(value)
    n = action.nargs
    if not isinstance(value, list) or (isinstance(n, int) and len(value) != n) or (n == "+" and not value):
        expected = f"{n} values" if isinstance(n, int) else "one or more values"
        raise ConfigError(f"{key} = {value!r}: expected an array of {expected}")
    return [one(v) for v in value]


def _given(action, argv) -> bool:
    return any(tok == o or tok.startswith(o + "=") for tok in argv for o in action.option_strings)


def apply_config(args) -> None:
    """Fill ``args`` from ``--config``: each key sets its option unless the option was given
    on the command line. Unknown keys and wrong types are ConfigErrors."""
    from .config import ConfigError, load_toml

    if args.config is None:
        return
    options = args._config_options
    for key, value in load_toml(args.config).items():
        where = f"config file {args.config!r}: {key}"
        if key not in options:
            raise ConfigError(f"{where}: unknown key; valid keys: {', '.join(options)}")
        try:
            value = _config_value(key, value, options[key])
        except ConfigError as exc:
            raise ConfigError(f"config file {args.config!r}: {exc}") from None
        if not _given(options[key], getattr(args, "_argv", ())):
            setattr(args, key, value)
    modes = [m for m in ("cohort", "percentiles", "sweep") if getattr(args, m) not in (None, False)]
    if len(modes) > 1:
        raise UsageError(f"{' and '.join('--' + m for m in modes)}: one of them at a time (from --config "
                         f"{args.config!r} and the command line)")


# --- patients from options and rows ------------------------------------------------------------

def _field_in(message: str) -> str | None:
    for f in sorted(OPTIONS, key=len, reverse=True):
        if message.startswith(f"Patient.{f}"):
            return f
    if message.startswith("Patient.plantarflexion_deg + dorsiflexion_deg"):
        return "plantarflexion_deg"
    return None


def make_patient(values: dict, where) -> Patient:
    """``Patient(**values)``; a bad value re-raised as UsageError prefixed by ``where(field)``."""
    try:
        return Patient(**values)
    except PatientError as exc:
        raise UsageError(f"{where(_field_in(str(exc)))}: {exc}") from None


def patient_from_args(args) -> Patient:
    missing = [o for o, v in (("--height-m", args.height_m), ("--mass-kg", args.mass_kg), ("--sex", args.sex))
               if v is None]
    if missing:
        raise UsageError(f"{', '.join(missing)}: missing; one patient needs --height-m H --mass-kg M "
                         "--sex female|male (or use --cohort, --percentiles or --sweep)")
    values = {"height_m": args.height_m, "mass_kg": args.mass_kg, "sex": args.sex,
              "plantarflexion_deg": args.plantar_deg, "dorsiflexion_deg": args.dorsi_deg,
              "strength_fraction": args.strength_fraction, "arm_torque_nm": args.arm_torque_nm}
    return make_patient(values, lambda f: OPTIONS.get(f, "patient"))


def _cell_number(text: str, where: str, column: str, valid: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{where}, column {column} = {text!r}: expected a number, {valid}") from None
    if not math.isfinite(v):
        raise UsageError(f"{where}, column {column} = {text!r}: expected a finite number, {valid}")
    return v


_VALID = {"height_m": f"in [{HEIGHT_RANGE_M[0]:g}, {HEIGHT_RANGE_M[1]:g}] m",
          "mass_kg": f"in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}] kg",
          "plantar_deg": f"in ({ANKLE_RANGE_DEG[0]:g}, {ANKLE_RANGE_DEG[1]:g}) deg",
          "dorsi_deg": f"in ({ANKLE_RANGE_DEG[0]:g}, {ANKLE_RANGE_DEG[1]:g}) deg",
          "strength_fraction": "in (0, 1]"}


def read_cohort(path, option: str = "--cohort") -> list[tuple[str, Patient]]:
    """(id, Patient) per row of a cohort CSV; UsageError naming the row, column and what is valid."""
    path = Path(path)
    head = f"{option} = {str(path)!r}"
    if path.is_dir():
        raise UsageError(f"{head}: is a directory; expected a CSV file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise UsageError(f"{head}: not found; expected a CSV file") from None
    except UnicodeDecodeError:
        raise UsageError(f"{head}: not UTF-8 text; expected a CSV file") from None
    except OSError as exc:
        raise UsageError(f"{head}: cannot be read ({exc.strerror or type(exc).__name__}); expected a CSV file") from None
    reader = csv.DictReader(io.StringIO(text))
    header = [h.strip() for h in (reader.fieldnames or [])]
    expected = (f"expected columns {', '.join(REQUIRED_COLUMNS)} and optionally "
                f"{', '.join(c for c in COLUMNS if c not in REQUIRED_COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    unknown = [c for c in header if c not in COLUMNS]
    if missing or unknown:
        what = "; ".join(([f"missing column(s) {', '.join(missing)}"] if missing else [])
                         + ([f"unknown column(s) {', '.join(repr(u) for u in unknown)}"] if unknown else []))
        raise UsageError(f"{head}: {what}; {expected}")
    if len(set(header)) != len(header):
        raise UsageError(f"{head}: a column repeats in the header {header}; {expected}")
    reader.fieldnames = header
    out, seen = [], set()
    for i, row in enumerate(reader, start=2):  # line 1 is the header
        if len(out) >= MAX_COHORT_ROWS:
            raise UsageError(f"{head}: more than {MAX_COHORT_ROWS} rows; expected at most {MAX_COHORT_ROWS}")
        if None in row:
            raise UsageError(f"{head}: row {i} has {len(header) + len(row[None])} values; expected {len(header)}, "
                             f"one per column")
        if all((v or "").strip() == "" for v in row.values()):
            continue
        where = f"{head}: row {i}"
        pid = (row.get("id") or "").strip()
        if not pid:
            raise UsageError(f"{where}, column id = '': expected a non-empty identifier")
        if pid in seen:
            raise UsageError(f"{where}, column id = {pid!r}: repeats an earlier row; expected unique ids")
        seen.add(pid)
        sex = (row.get("sex") or "").strip().lower()
        if sex not in SEXES:
            raise UsageError(f"{where}, column sex = {row.get('sex')!r}: expected one of {', '.join(SEXES)}")
        values = {"sex": sex}
        for column, fld in COLUMNS.items():
            if fld is None or fld == "sex":
                continue
            cell = (row.get(column) or "").strip()
            if cell == "":
                if column in REQUIRED_COLUMNS:
                    raise UsageError(f"{where}, column {column} = '': expected a number, {_VALID[column]}")
                continue
            values[fld] = _cell_number(cell, where, column, _VALID[column])
        out.append((pid, make_patient(values, lambda f, w=where: f"{w}, column {FIELD_COLUMNS.get(f, f)}")))
    if not out:
        raise UsageError(f"{head}: no patients; expected a header and at least one row")
    return out


def percentile_cohort() -> list[tuple[str, Patient]]:
    """The NHANES percentile patients: the same percentile of height and of mass, per sex."""
    t = percentile_table()
    out = []
    for sex in SEXES:
        for pct in sorted({k[2] for k in t if k[1] == sex}):
            out.append((f"{sex}-p{pct}", Patient(height_m=t[("height_m", sex, pct)].value,
                                                 mass_kg=t[("mass_kg", sex, pct)].value, sex=sex)))
    return out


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
    check_count("--block-size", args.block_size, 1, MAX_BLOCK_SIZE, "patients per record")
    if args.jobs is not None:
        check_count("--jobs", args.jobs, 1, 256, "local processes")
    engine.check_scheduler(args)
    with naming("--bounds-mm"):
        ProblemConfig(objective="torque", points=args.points, lower_mm=args.bounds_mm[0], upper_mm=args.bounds_mm[1])
    check_range("--safety-fraction", args.safety_fraction, 0.0, 1.0, "", lo_open=True,
                why="target swing = (P + D) * S")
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


def _solver(args):
    return patient_cohort.redesign_solver(args.solver, args.points, args.bounds_mm)


def cohort_config(args, prepared: Prepared) -> CohortStudyConfig:
    """The cohort study of ``--cohort`` / ``--percentiles`` from the checked options."""
    return CohortStudyConfig(patients=prepared.patients, design_mm=tuple(float(v) for v in args.design),
                             model=prepared.model, mounting=args.mounting, redesign=bool(args.redesign),
                             safety_fraction=args.safety_fraction, points=args.points,
                             bounds_mm=tuple(args.bounds_mm), solver=args.solver, block_size=args.block_size,
                             jobs=args.jobs, scheduler=args.scheduler)


def _print_one(s: dict) -> None:
    p, v = s["patient"], s["verdict"]
    print(f"patient               {p['height_m']:g} m, {p['mass_kg']:g} kg, {p['sex']}, ankle "
          f"{p['plantarflexion_deg']:g} plantar / {p['dorsiflexion_deg']:g} dorsi deg, strength "
          f"{p['strength_fraction']:g}")
    print(f"device r1..r4         {' / '.join(f'{x:.2f}' for x in s['lengths_mm'])} mm")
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
        print(f"redesign              {' / '.join(f'{x:.2f}' for x in rd['lengths_mm'])} mm, swing "
              f"{rd['rocker_range_deg']:.4f} deg (target {rd['target_range_deg']:.4f}), {ok}")
        if rd["hand_torque_nm"] is not None:
            print(f"                      {rd['max_input_torque_nm']:.3f} N m crank, {rd['hand_torque_nm']:.3f} N m "
                  f"hand, verdict {rd['verdict']['overall']}")


def evaluate(patients, prepared: Prepared, args, solver=None) -> list[dict]:
    """check_summary (+ redesign) per (id, patient)."""
    rows, warm = [], None
    for pid, patient in patients:
        s = {"id": pid, **check_summary(check_device(patient, prepared.design, prepared.model, args.mounting,
                                                     CHECK_POINTS))}
        if solver is not None:
            rd = redesign(patient, solver, prepared.model, args.safety_fraction, prepared.design, args.mounting, warm)
            warm = rd["_result"] if rd["success"] else warm
            s["redesign"] = rd
        rows.append(s)
    return rows



def sweep(design: Design, model: LoadModel, heights_m, masses_kg, base: dict, mounting: str,
          points: int = CHECK_POINTS, solver=None, safety_fraction: float = 0.9) -> dict:
    """{sex: {"torque_margin", "min_factor_of_safety", "verdict" (codes): 2-D arrays [mass, height]}}.
    With ``solver`` (an IPOPT solver, :func:`_solver`) also the device designed for each
    patient of the grid (:func:`redesign`, warm-started from its neighbour along the grid):
    its peak hand torque ("redesign_hand_torque_nm") and rocker length ("redesign_rocker_mm"),
    NaN where no verified design was found ("redesign_failed" counts them)."""
    out = {}
    for sex in SEXES:
        shape = (len(masses_kg), len(heights_m))
        margin, fos, code = np.empty(shape), np.empty(shape), np.empty(shape, dtype=int)
        hand, rocker = np.full(shape, np.nan), np.full(shape, np.nan)
        warm = None
        for i, m in enumerate(masses_kg):
            for j, h in enumerate(heights_m):
                patient = Patient(height_m=float(h), mass_kg=float(m), sex=sex, **base)
                c = check_device(patient, design, model, mounting, points)
                margin[i, j], fos[i, j] = c.torque_margin, c.min_factor_of_safety
                code[i, j] = verdict_code(c.verdict)
                if solver is not None:
                    rd = redesign(patient, solver, model, safety_fraction, design, mounting, warm)
                    if rd["success"] and rd["hand_torque_nm"] is not None:
                        hand[i, j], rocker[i, j] = rd["hand_torque_nm"], rd["lengths_mm"][3]
                        warm = rd["_result"]
        out[sex] = {"torque_margin": margin, "min_factor_of_safety": fos, "verdict": code}
        if solver is not None:
            out[sex] |= {"redesign_hand_torque_nm": hand, "redesign_rocker_mm": rocker}
    return out


CRITERIA = ("range", "torque", "stress", "fit")
VERDICT_LABELS = ("pass", *(f"fail: {c}" for c in CRITERIA), "fail: several")


def verdict_code(v: dict) -> int:
    failed = [k for k in CRITERIA if v[k] == "fail"]
    if not failed:
        return 0
    return len(CRITERIA) + 1 if len(failed) > 1 else 1 + CRITERIA.index(failed[0])


def plot_heat_maps(heights_m, masses_kg, grids: dict, quantity: str, stem, *, title: str, dpi: int = 150,
                   nhanes: bool = True) -> list[Path]:
    """One panel per sex of ``grids[sex][quantity]`` over height x mass; png + pdf."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from .figures import _figure, save_figure

    fig = _figure(9.0, 3.8)
    axes = fig.subplots(1, len(grids), sharey=True)
    dh, dm = (heights_m[-1] - heights_m[0]) / (len(heights_m) - 1), (masses_kg[-1] - masses_kg[0]) / (len(masses_kg) - 1)
    ext = [heights_m[0] - dh / 2, heights_m[-1] + dh / 2, masses_kg[0] - dm / 2, masses_kg[-1] + dm / 2]
    if quantity == "verdict":
        cmap = ListedColormap(["tab:green", "tab:orange", "tab:red", "tab:purple", "tab:brown", "0.3"])
        norm = BoundaryNorm(np.arange(-0.5, len(VERDICT_LABELS)), cmap.N)
    else:
        cmap, norm = "viridis", None
    t = percentile_table() if nhanes else {}
    for ax, (sex, g) in zip(np.atleast_1d(axes), grids.items()):
        im = ax.imshow(g[quantity], origin="lower", aspect="auto", extent=ext, cmap=cmap, norm=norm,
                       interpolation="nearest")
        if t:
            for pct in (5, 50, 95):
                ax.plot(t[("height_m", sex, pct)].value, t[("mass_kg", sex, pct)].value, "w^", ms=6, mec="k",
                        label="NHANES 5th/50th/95th" if pct == 5 else None)
        ax.set_title(sex)
        if t:
            ax.legend(loc="upper left", fontsize="small")
        ax.set_xlabel("height (m)")
        if quantity != "verdict":
            fig.colorbar(im, ax=ax)
    np.atleast_1d(axes)[0].set_ylabel("body mass (kg)")
    if quantity == "verdict":
        cb = fig.colorbar(im, ax=list(np.atleast_1d(axes)), ticks=range(len(VERDICT_LABELS)))
        cb.ax.set_yticklabels(VERDICT_LABELS)
    fig.suptitle(title)
    return save_figure(fig, stem, dpi=dpi)


SWEEP_TITLES = {"torque_margin": "hand-torque margin (available / needed)",
                "min_factor_of_safety": "smallest factor of safety of the links",
                "verdict": "verdict"}
REDESIGN_TITLES = {"redesign_hand_torque_nm": "each patient's own device: peak hand torque (N m)",
                   "redesign_rocker_mm": "each patient's own device: rocker r4 (mm)"}


def write_sweep(out: Path, design: Design, model: LoadModel, args, dpi: int = 150) -> dict:
    heights = np.linspace(*args.heights_m, args.grid)
    masses = np.linspace(*args.masses_kg, args.grid)
    base = {"plantarflexion_deg": args.plantar_deg, "dorsiflexion_deg": args.dorsi_deg,
            "strength_fraction": args.strength_fraction, "arm_torque_nm": args.arm_torque_nm}
    solver = _solver(args) if args.redesign else None
    grids = sweep(design, model, heights, masses, base, args.mounting, solver=solver,
                  safety_fraction=args.safety_fraction)
    rows = []
    for sex, g in grids.items():
        for i, m in enumerate(masses):
            for j, h in enumerate(heights):
                row = {"sex": sex, "height_m": h, "mass_kg": m, "torque_margin": g["torque_margin"][i, j],
                       "min_factor_of_safety": g["min_factor_of_safety"][i, j],
                       "verdict": VERDICT_LABELS[g["verdict"][i, j]]}
                for q in REDESIGN_TITLES:
                    if q in g:  # an empty cell (no verified design) stays empty in the CSV
                        row[q] = None if np.isnan(g[q][i, j]) else float(g[q][i, j])
                rows.append(row)
    paths = [write_rows_csv(out / "sweep.csv", rows, rows[0].keys())]
    titles = {**SWEEP_TITLES, **(REDESIGN_TITLES if solver is not None else {})}
    for q, title in titles.items():
        prefix = "" if q in REDESIGN_TITLES else f"{device_text(design)}: "
        paths += plot_heat_maps(heights, masses, grids, q, out / f"sweep_{q}", title=prefix + title, dpi=dpi)
    return {"paths": paths, "grids": grids, "heights_m": heights, "masses_kg": masses}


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
        return 0
    if prepared.mode == "one":
        solver = _solver(args) if args.redesign else None
        rows = evaluate(prepared.patients, prepared, args, solver)
        failed_redesign = any(not r["redesign"]["success"] for r in rows if "redesign" in r)
        s = {k: v for k, v in rows[0].items() if k != "id"}
        if args.json:
            print(json.dumps(_jsonable(s)))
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
    paths = patient_cohort.write_outputs(cohort, name, caption, bool(args.redesign))
    failed_redesign = any(not r["redesign"]["success"] for r in cohort.rows() if "redesign" in r)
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
                                      args.points, args.bounds_mm, args.cohort_objective, args.mounting)
        dpaths = write_cohort_device(prepared.out_dir, device)
        failed_device = not device["success"]
        if not args.json:
            c = device["common_mm"]
            print(f"cohort device: ground {c['ground']:.2f}, coupler {c['coupler']:.2f}, rocker {c['rocker']:.2f} mm"
                  f" ({'verified' if device['success'] else 'NOT verified: ' + device['message']})")
            for st in device["settings"]:
                print(f"  setting {st['target_range_deg']:g} deg: crank {st['crank_mm']:.2f} mm, swing "
                      f"{st['rocker_range_deg']:.4f} deg, hand {st['max_hand_torque_nm']:.3f} N m, suits "
                      f"{len(st['suits'])}/{len(prepared.patients)}")
            print(f"wrote {', '.join(str(p) for p in dpaths)}")
        if failed_device:
            print(f"ankle-design patients: error: the cohort device did not end verified (see {dpaths[2]})",
                  file=sys.stderr)
    if failed_redesign:
        print(f"ankle-design patients: error: a redesign did not end verified (see {paths[0]})", file=sys.stderr)
    return 1 if failed_redesign or failed_device else 0


def main(argv=None) -> int:
    from .cli import main as cli_main

    return cli_main(["patients", *(sys.argv[1:] if argv is None else argv)])


# --- the reproduce section ---------------------------------------------------------------------

def reproduce_section(ctx) -> None:
    """The paper's subject, the NHANES percentile patients and one heat map, for the
    configured design (a coarser sweep under ``--quick``)."""
    design = dataclasses.replace(Design(), lengths=ctx.config.design.lengths)
    model = LoadModel()
    subject = check_summary(check_device(Patient.paper_subject(), design, model))
    rows = [{"id": "paper subject", **subject}]
    rows += [{"id": pid, **check_summary(check_device(p, design, model))} for pid, p in percentile_cohort()]
    flat = [flat_row(r) for r in rows]
    ctx.table("patients_percentiles", flat, TEX_COLUMNS,
              COHORT_CAPTION.format(device=device_text(design), fos=design.safety_factor)
              + " Rows: the paper's 1.80 m, 150 kg subject (a man), then NHANES 2021-2023 adults with the "
                "same percentile of height and mass (a convention, not a joint percentile); ankle window "
                "50/30 deg, full strength, Winter's foot + shank weight at the foot's centre of mass with "
                "the heel at O4.",
              {k: v for k, v in TEX_FORMATS.items() if k in dict(TEX_COLUMNS)})
    grid = 5 if ctx.config.quick else 12
    heights, masses = np.linspace(*DEFAULT_HEIGHTS_M, grid), np.linspace(*DEFAULT_MASSES_KG, grid)
    grids = sweep(design, model, heights, masses, {}, "window_centre", points=720 if ctx.config.quick else CHECK_POINTS)
    ctx.figure("patients_torque_margin",
               f"Hand-torque margin (available arm torque / peak hand torque through the 11:33 chain) of the "
               f"device {device_text(design)} over heights {DEFAULT_HEIGHTS_M[0]:g}-{DEFAULT_HEIGHTS_M[1]:g} m "
               f"and masses {DEFAULT_MASSES_KG[0]:g}-{DEFAULT_MASSES_KG[1]:g} kg ({grid} x {grid} per sex; "
               "71 / 33 N m for men / women at full strength). Triangles: NHANES 5th/50th/95th percentile.",
               lambda stem: plot_heat_maps(heights, masses, grids, "torque_margin", stem,
                                           title="hand-torque margin", dpi=ctx.dpi))
    device = design_cohort_device(percentile_cohort(), REPRODUCE_SETTINGS_DEG, model, design,
                                  120 if ctx.config.quick else 360, REDESIGN_BOUNDS_MM)
    c, wc = device["common_mm"], device["worst_case"]
    ctx.table("patients_cohort_device", setting_rows(device), COHORT_TABLE_COLUMNS,
              f"One device for the NHANES percentile patients: ground {c['ground']:.2f}, coupler "
              f"{c['coupler']:.2f}, rocker {c['rocker']:.2f} mm and a crank hole per swing setting, least peak "
              f"hand torque of the worst setting at the load of {wc['load_patient']} against the "
              f"{wc['hand_capacity_nm']:g} N m of {wc['capacity_patient']}; every setting "
              f"{'verified' if device['success'] else 'NOT verified'} on the 0.01° grid "
              f"({'120' if ctx.config.quick else '360'}-angle NLP grid).",
              {k: v for k, v in COHORT_TABLE_FORMATS.items()})
    worst = {sex: float(np.min(g["torque_margin"])) for sex, g in grids.items()}
    ctx.bullets([
        f"The paper's subject: F_E = {subject['load_n']:.2f} N at r_E = {subject['load_arm_mm']:.1f} mm (heel at "
        f"O4, load at the foot's centre of mass) gives {subject['max_input_torque_nm']:.2f} N m on the crank, "
        f"not the paper's 3.82 N m (which any F_E r_E = 7.532 N m gives, docs/MODEL.md); "
        f"{subject['hand_torque_nm']:.2f} N m at the hand against 71 N m available.",
        f"Smallest hand-torque margin over the sweep: {worst['female']:.1f} (women), {worst['male']:.1f} (men): "
        "at full strength torque never limits who can use the paper's device; neither does stress "
        f"(smallest factor of safety {min(float(np.min(g['min_factor_of_safety'])) for g in grids.values()):.1f}). "
        "The range of motion does: the swing of "
        f"{subject['device_swing_deg']:.2f} deg is unsafe for any patient whose ankle window is smaller.",
    ])
    ctx.summary.update({"cohort_device": {k: _jsonable(device[k]) for k in ("success", "common_mm", "cranks_mm",
                                                                             "max_hand_torque_nm", "max_violation")},
                        "paper_subject": _jsonable(subject), "min_torque_margin": worst,
                        "sweep_grid": grid, "percentile_rows": len(rows) - 1})
