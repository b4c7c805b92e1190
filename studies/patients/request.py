"""What `ankle-design patients` runs: :class:`PatientsRequest`, one frozen config of every
option (the one patient, the device and load, the redesign, the many patients, the cohort
device), validated on construction with errors naming the field; its fields' metadata are
the command's options (:mod:`studies.command`), its field names the keys of a ``--config``
TOML file. The checks that need a file or the output directory (the cohort CSV, ``--out``
given or missing for the mode) are :func:`studies.patients.checked_patients`'."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from formulation.design import Design, LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.patient import (HEIGHT_RANGE_M, LOAD_CASES, MASS_RANGE_KG, MASS_TABLES, MOUNTINGS, SEXES, LoadModel,
                                 Patient, PatientError)
from formulation.problem import MAX_POINTS, ProblemConfig

from .. import engine
from ..command import Option, cli
from ..validate import FieldError, check_count, check_range, check_time_ratio, finite_float
from .cohort import BLOCK_SIZE, CHECK_BLOCK_SIZE
from .device import COHORT_OBJECTIVES
from .rows import REDESIGN_BOUNDS_MM
from .sweep import DEFAULT_HEIGHTS_M, DEFAULT_MASSES_KG

MAX_GRID = 60
MAX_SETTINGS = 6  # crank holes of the cohort device (solvers.multi_setting.MAX_SETTINGS)
REDESIGN_SOLVERS = ("sqp", "ipopt")
MAX_BLOCK_SIZE = 100_000
MODES = ("cohort", "percentiles", "sweep")
ONE, DEVICE, REDESIGN, MANY = "one patient", "device and load", "redesign", "many patients"
COHORT_DEVICE = "one device for the cohort (with --cohort or --percentiles)"
#: the fields of one patient's check and redesign: what a request of the web app may set
#: (ankle_design.web); the others name files, modes and executors
ONE_PATIENT_KEYS = ("height_m", "mass_kg", "sex", "plantar_deg", "dorsi_deg", "strength_fraction", "arm_torque_nm",
                    "design", "load_case", "masses", "strap_preload_n", "mounting", "redesign", "solver",
                    "safety_fraction", "bounds_mm", "points", "time_ratio_bounds")
#: the request's patient fields -> Patient's
PATIENT_FIELDS = {"height_m": "height_m", "mass_kg": "mass_kg", "sex": "sex", "plantar_deg": "plantarflexion_deg",
                  "dorsi_deg": "dorsiflexion_deg", "strength_fraction": "strength_fraction",
                  "arm_torque_nm": "arm_torque_nm"}
#: a placeholder patient's body, to check the ankle, strength and arm fields of a request
#: without one (a sweep's or a cohort's)
_PLACEHOLDER = {"height_m": 1.7, "mass_kg": 70.0, "sex": "male"}


def _option(flag, text, section, **kwargs):
    return cli(Option(flag, text, section=section, **kwargs))


def _pair(name, value) -> str:
    return f"{name} = {' '.join(format(v, 'g') for v in value)}"


@dataclass(frozen=True)
class PatientsRequest(engine.RunsOnExecutor):
    """Every input of ``ankle-design patients`` (the module docstring of
    :mod:`studies.patients`); its mode is :attr:`mode`. Numbers given as ints and arrays as
    lists are taken as floats and tuples."""

    height_m: float | None = field(default=None, metadata=_option(
        "--height-m", f"stature, m, in [{HEIGHT_RANGE_M[0]:g}, {HEIGHT_RANGE_M[1]:g}]", ONE, metavar="H",
        type=finite_float))
    mass_kg: float | None = field(default=None, metadata=_option(
        "--mass-kg", f"body mass, kg, in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}]", ONE, metavar="M",
        type=finite_float))
    sex: str | None = field(default=None, metadata=_option(
        "--sex", "sets the segment data and the default arm torque", ONE, choices=SEXES))
    plantar_deg: float = field(default=50.0, metadata=_option(
        "--plantar-deg", "plantarflexion limit from neutral, deg, in (0, 180) (default: {default}, the paper's)", ONE,
        metavar="P", type=finite_float))
    dorsi_deg: float = field(default=30.0, metadata=_option(
        "--dorsi-deg", "dorsiflexion limit from neutral, deg, in (0, 180); P + D < 180 (default: {default})", ONE,
        metavar="D", type=finite_float))
    strength_fraction: float = field(default=1.0, metadata=_option(
        "--strength-fraction", "fraction of the healthy arm torque available, in (0, 1] (a paretic arm: often "
        "0.4-0.8) (default: {default})", ONE, metavar="F", type=finite_float))
    arm_torque_nm: float | None = field(default=None, metadata=_option(
        "--arm-torque-nm", "healthy arm torque at the hand, N m, in (0, 1000] (default: the paper's 71 for men, "
        "33 for women)", ONE, metavar="NM", type=finite_float))
    design: tuple[float, float, float, float] = field(default=tuple(PAPER_LENGTHS_MM), metadata=_option(
        "--design", f"the device's link lengths, mm, a crank-rocker (default: the paper's {list(PAPER_LENGTHS_MM)})",
        DEVICE, nargs=4, type=finite_float, metavar=("R1", "R2", "R3", "R4")))
    load_case: str = field(default="foot_shank", metadata=_option(
        "--load-case", "what rests on the rail (default: {default}, the paper's leg weight)", DEVICE,
        choices=LOAD_CASES))
    masses: str = field(default="winter", metadata=_option(
        "--masses", "segment mass fractions: Winter (both sexes) or de Leva 1996 (per sex) (default: {default})",
        DEVICE, choices=MASS_TABLES))
    strap_preload_n: float = field(default=0.0, metadata=_option(
        "--strap-preload-n", "extra downward force at the foot, N, in [0, 2000] (default: {default})", DEVICE,
        metavar="N", type=finite_float))
    mounting: str = field(default="window_centre", metadata=_option(
        "--mounting", "where the swing sits in the patient's window: its middle at the window's middle (the foot "
        "plate set per patient) or at neutral (default: {default})", DEVICE, choices=MOUNTINGS))
    redesign: bool = field(default=False, metadata=_option(
        "--redesign", "also design a device for the patient(s) (--solver, IPOPT behind SQP)", REDESIGN, const=True))
    solver: str = field(default="sqp", metadata=_option(
        "--solver", "the redesign's NLP solver: sqp (the fast path, IPOPT when it fails) or ipopt "
        "(default: {default})", REDESIGN, choices=REDESIGN_SOLVERS))
    safety_fraction: float = field(default=0.9, metadata=_option(
        "--safety-fraction", "target swing = (P + D) * S, S in (0, 1] (default: {default})", REDESIGN, metavar="S",
        type=finite_float))
    bounds_mm: tuple[float, float] = field(default=tuple(REDESIGN_BOUNDS_MM), metadata=_option(
        "--bounds-mm", f"link-length box of the redesign, mm, in (0, 2000] (default: {list(REDESIGN_BOUNDS_MM)}; "
        "the paper's 100 mm floor cannot swing less than about 39 deg with links up to 300 mm)", REDESIGN, nargs=2,
        type=finite_float, metavar=("LO", "HI")))
    time_ratio_bounds: tuple[float, float] | None = field(default=None, metadata=_option(
        "--time-ratio-bounds", "with --redesign: the redesign's time ratio Q (slow stroke over fast stroke) within "
        "LO..HI, 1 <= LO <= HI <= 5; 1 1.05 asks for a nearly symmetric device (default: free)", REDESIGN, nargs=2,
        type=finite_float, metavar=("LO", "HI")))
    points: int = field(default=360, metadata=_option(
        "--points", f"crank angles of the NLP grid, 8..{MAX_POINTS} (default: {{default}})", REDESIGN, type=int))
    cohort: str | None = field(default=None, metadata=_option(
        "--cohort", "a CSV file of patients (columns: id, sex, height_m, mass_kg; optional plantar_deg, dorsi_deg, "
        "strength_fraction)", MANY, metavar="FILE", group="mode"))
    percentiles: bool = field(default=False, metadata=_option(
        "--percentiles", "the NHANES 2021-2023 5th/50th/95th percentile women and men", MANY, const=True,
        group="mode"))
    sweep: bool = field(default=False, metadata=_option(
        "--sweep", "heights x masses per sex: heat maps", MANY, const=True, group="mode"))
    heights_m: tuple[float, float] = field(default=tuple(DEFAULT_HEIGHTS_M), metadata=_option(
        "--heights-m", f"sweep heights, m (default: {list(DEFAULT_HEIGHTS_M)})", MANY, nargs=2, type=finite_float,
        metavar=("LO", "HI")))
    masses_kg: tuple[float, float] = field(default=tuple(DEFAULT_MASSES_KG), metadata=_option(
        "--masses-kg", f"sweep masses, kg (default: {list(DEFAULT_MASSES_KG)})", MANY, nargs=2, type=finite_float,
        metavar=("LO", "HI")))
    grid: int = field(default=12, metadata=_option(
        "--grid", f"sweep points per axis, 2..{MAX_GRID} (default: {{default}})", MANY, type=int))
    block_size: int | None = field(default=None, metadata=_option(
        "--block-size", f"patients per record of --cohort / --percentiles, 1..{MAX_BLOCK_SIZE}: a killed run loses "
        f"at most the blocks in progress (default: {BLOCK_SIZE} with --redesign, {CHECK_BLOCK_SIZE} for the check "
        "alone)", MANY, metavar="K", type=int))
    jobs: int | None = None
    scheduler: str | None = None
    settings_deg: tuple[float, ...] | None = field(default=None, metadata=_option(
        "--settings-deg", f"design one device with a crank hole per swing setting, deg, each in (0, 180), at most "
        f"{MAX_SETTINGS} (e.g. 40 60 80): cohort_device.csv/.tex/.json in --out", COHORT_DEVICE, nargs="+",
        type=finite_float, metavar="D"))
    cohort_objective: str = field(default="torque", metadata=_option(
        "--cohort-objective", "the cohort device's objective: the worst setting's peak hand torque, or the compact "
        "sum r1 + r3 + r4 + mean crank (default: {default})", COHORT_DEVICE, choices=COHORT_OBJECTIVES))

    def __post_init__(self):
        self._normalise()
        self.executor  # validates jobs and scheduler
        check_count("points", self.points, 8, MAX_POINTS, "crank angles of the NLP grid")
        check_count("grid", self.grid, 2, MAX_GRID, "sweep points per axis")
        if self.block_size is not None:
            check_count("block_size", self.block_size, 1, MAX_BLOCK_SIZE, "patients per record")
        for name, allowed in (("sex", SEXES), ("load_case", LOAD_CASES), ("masses", MASS_TABLES),
                              ("mounting", MOUNTINGS), ("solver", REDESIGN_SOLVERS),
                              ("cohort_objective", COHORT_OBJECTIVES)):
            value = getattr(self, name)
            if not (value is None and name == "sex") and value not in allowed:
                raise ValueError(f"{name} = {value!r}: expected one of {', '.join(allowed)}")
        for name in ("redesign", "percentiles", "sweep"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} = {getattr(self, name)!r}: expected true or false")
        if self.cohort is not None and (not isinstance(self.cohort, str) or not self.cohort):
            raise ValueError(f"cohort = {self.cohort!r}: expected the path of a CSV file")
        try:
            ProblemConfig(objective="torque", points=self.points, lower_mm=self.bounds_mm[0],
                          upper_mm=self.bounds_mm[1])
        except ValueError as exc:
            raise ValueError(f"bounds_mm: {exc}") from None
        check_range("safety_fraction", self.safety_fraction, 0.0, 1.0, "", lo_open=True,
                    why="target swing = (P + D) * S")
        if self.time_ratio_bounds is not None:
            check_time_ratio("time_ratio_bounds", self.time_ratio_bounds)
            if not self.redesign:
                raise FieldError(f"{_pair('time_ratio_bounds', self.time_ratio_bounds)}: only with redesign (it "
                                 "bounds the designed device's time ratio)", "time_ratio_bounds",
                                 "{option}: only with --redesign (it bounds the designed device's time ratio)")
        try:
            self.model
        except ValueError as exc:
            raise ValueError(f"strap_preload_n = {self.strap_preload_n!r}: {exc}") from None
        try:
            self.device
        except ValueError as exc:
            raise ValueError(f"design: {exc}") from None
        self._check_modes()
        self._check_settings()
        if self.sweep:
            for name, (lo, hi), unit in (("heights_m", HEIGHT_RANGE_M, "m"), ("masses_kg", MASS_RANGE_KG, "kg")):
                pair = getattr(self, name)
                for v in pair:
                    check_range(name, v, lo, hi, unit)
                if not pair[0] < pair[1]:
                    raise ValueError(f"{_pair(name, pair)} {unit}: expected LO < HI, both in [{lo:g}, {hi:g}] {unit}")
        self._patient(_PLACEHOLDER)

    def _normalise(self) -> None:
        """Whole numbers given for the real-number fields as floats, lists as tuples (what a
        TOML file or a JSON body gives), each of the right length."""
        def real(name, value):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name} = {value!r}: expected a finite number")
            return float(value)

        for name in ("height_m", "mass_kg", "plantar_deg", "dorsi_deg", "strength_fraction", "arm_torque_nm",
                     "strap_preload_n", "safety_fraction"):
            value = getattr(self, name)
            if value is not None or name not in ("height_m", "mass_kg", "arm_torque_nm"):
                object.__setattr__(self, name, real(name, value))
        for name, count in (("design", 4), ("bounds_mm", 2), ("time_ratio_bounds", 2), ("heights_m", 2),
                            ("masses_kg", 2), ("settings_deg", None)):
            value = getattr(self, name)
            if value is None and name in ("time_ratio_bounds", "settings_deg"):
                continue
            if not isinstance(value, (tuple, list)) or (count is not None and len(value) != count):
                raise ValueError(f"{name} = {value!r}: expected {count or 'one or more'} finite numbers")
            object.__setattr__(self, name, tuple(real(name, v) for v in value))

    def _check_modes(self) -> None:
        modes = [m for m in MODES if getattr(self, m) not in (None, False)]
        if len(modes) > 1:
            raise FieldError(f"{' and '.join(modes)}: one of them at a time", modes[-1],
                             f"{' and '.join('--' + m for m in modes)}: one of them at a time (from --config and "
                             "the command line)")
        given = [name for name in ("height_m", "mass_kg", "sex") if getattr(self, name) is not None]
        if modes and given:
            raise FieldError(f"{', '.join(given)}: one patient's fields, not with {modes[0]}", given[0],
                             f"{', '.join('--' + g.replace('_', '-') for g in given)}: one-patient options, not with "
                             "--cohort, --percentiles or --sweep")

    def _check_settings(self) -> None:
        settings = self.settings_deg
        if settings is None:
            return
        if not 1 <= len(settings) <= MAX_SETTINGS:
            raise ValueError(f"settings_deg: {len(settings)} values; expected 1..{MAX_SETTINGS} swings, deg")
        for v in settings:
            if not 0.0 < v < 180.0:
                raise ValueError(f"settings_deg = {v!r} deg: expected a finite swing in (0, 180) deg")
        if len(set(settings)) != len(settings):
            raise ValueError(f"{_pair('settings_deg', settings)}: a setting repeats; expected distinct swings")
        if self.sweep:
            raise FieldError("settings_deg: not with sweep (the cohort device needs cohort or percentiles)",
                             "settings_deg", "{option}: not with --sweep (the cohort device needs --cohort or "
                             "--percentiles)")
        if self.cohort is None and not self.percentiles:
            raise FieldError("settings_deg: only with cohort or percentiles (one device for the patients of a "
                             "cohort)", "settings_deg", "{option}: only with --cohort or --percentiles (one device "
                             "for the patients of a cohort)")

    def _patient(self, body: dict) -> Patient:
        """The Patient of the request's fields (``body``: height, mass and sex where the
        request has none); a refusal names the request's field and its value."""
        values = {PATIENT_FIELDS[name]: getattr(self, name) for name in PATIENT_FIELDS}
        values.update({name: v for name, v in body.items() if values[name] is None})
        try:
            return Patient(**values)
        except PatientError as exc:
            text = str(exc)
            if "+ dorsiflexion_deg" in text:
                raise ValueError(f"plantar_deg = {self.plantar_deg!r} + dorsi_deg = {self.dorsi_deg!r}: {text}") \
                    from None
            name = next((n for n, p in sorted(PATIENT_FIELDS.items(), key=lambda item: -len(item[1]))
                         if text.startswith(f"Patient.{p}")), None)
            raise ValueError(f"{name} = {getattr(self, name)!r}: {text}" if name else text) from None

    @property
    def mode(self) -> str:
        """``one``, ``cohort``, ``percentiles`` or ``sweep``."""
        return next((m for m in MODES if getattr(self, m) not in (None, False)), "one")

    @property
    def patient(self) -> Patient | None:
        """The one patient: None unless height, mass and sex are all given."""
        if any(getattr(self, name) is None for name in ("height_m", "mass_kg", "sex")):
            return None
        return self._patient({})

    @property
    def model(self) -> LoadModel:
        return LoadModel(case=self.load_case, masses=self.masses, strap_preload_n=self.strap_preload_n)

    @property
    def device(self) -> Design:
        """The device checked: ``design``, a crank-rocker."""
        return Design(lengths=require_crank_rocker(LinkLengths.from_mm(*self.design)))

    @property
    def base(self) -> dict:
        """The Patient fields every patient of a sweep shares."""
        return {"plantarflexion_deg": self.plantar_deg, "dorsiflexion_deg": self.dorsi_deg,
                "strength_fraction": self.strength_fraction, "arm_torque_nm": self.arm_torque_nm}

    @property
    def cohort_block_size(self) -> int:
        return self.block_size or (BLOCK_SIZE if self.redesign else CHECK_BLOCK_SIZE)
