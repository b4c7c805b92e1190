"""`ankle-design classical`: the classical crank-rocker problem, the least worst
transmission-angle deviation max |gamma - 90 deg| over the crank-rockers of a given rocker
swing psi and time ratio Q, over a grid of swings and time ratios, for each of the two
families of slow stroke (the rocker turning with the crank, or against it) apart.

This module is the study the engine runs (:mod:`studies.engine`, by the name
``studies.classical``): its config, its cases, their solve. The rest of the package:
:mod:`~studies.classical.outputs` (records -> the grid, the LaTeX table, the CSV, the chart,
summary.json, the reproduce section), :mod:`~studies.classical.chart` (the design chart)
and :mod:`~studies.classical.cli` (the ``ankle-design classical`` options).

* **plan** (:func:`plan`): for each swing and each Q > 1 one :class:`Case` per family; for
  Q = 1 one case (the two families are one there).
* **solve** (:func:`solve_case`): Q > 1: the NLP with the objective ``transmission``, the
  rocker range psi and the time ratio Q as equalities, the family as the sign of the
  time-ratio angle (formulation.time_ratio), nothing else binding (transmission limits
  0-180 deg, no singularity margin, a 1 N load), the ground fixed at ``ground_mm`` (the
  objective is scale-free) and a length box wide enough not to bind (a result with a length
  on the box says so: its value is then the box's, not the classical optimum). It starts from
  members of the family itself, the textbook construction
  (:func:`formulation.time_ratio.dead_centre_family`), spread along it; the answer is the
  best verified one. A family of which the construction finds no member in the box (it
  samples the whole family, finely) has no crank-rocker there, and is recorded so. Q = 1: no optimum exists (the deviation tends to psi/2 only as the
  coupler grows without bound, formulation.time_ratio): the record holds that limit, in
  closed form, marked not attained.
* **records, resume, executors**: the engine's (``--jobs``, ``--scheduler``, ``--out``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from formulation.design import Design, ExternalLoad
from formulation.problem import MAX_POINTS, ProblemConfig
from formulation.time_ratio import MAX_TIME_RATIO, unit_time_ratio_deviation_limit_deg
from solvers.registry import NLP_SOLVERS

from .. import engine
from ..command import Option, cli
from ..engine.provenance import config_digest
from ..validate import MAX_STARTS, FieldError, finite_float

FAMILIES = ("with-crank", "against-crank")
UNIT = "neither"  # the one case at Q = 1, where the strokes are equal
MAX_GRID_VALUES = 60  # swings or time ratios: the table's rows and columns
#: a 1 N load: the stress rows never bind, the problem is the kinematic one of the textbooks
KINEMATIC_DESIGN = Design(load=ExternalLoad(force_n=1.0))
#: a length this close to the box (mm) counts as on it
BOX_TOLERANCE_MM = 1e-6


def check_grid(owner: str, name: str, values, lo: float, hi: float, lo_open: bool, hi_open: bool = False, *,
               unit: str = "", meaning: str = "") -> None:
    """A grid of swings or time ratios: 1..MAX_GRID_VALUES distinct finite numbers in
    [lo, hi] (``lo_open``, ``hi_open``: without that end). Else FieldError naming
    ``owner.name`` and the values, and for the option that set them the value refused and
    the valid range, worded with the values' ``unit`` (e.g. "deg") and, after it, their
    ``meaning`` when given."""
    def refuse(message, option_message):
        raise FieldError(f"{owner}.{name}{message}", name, "{option}" + option_message)

    shown = " ".join(f"{v:g}" for v in values) if isinstance(values, tuple) else repr(values)
    in_unit = f" {unit}" if unit else ""
    valid = (f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{in_unit}"
             + (f" ({meaning})" if meaning else ""))
    if isinstance(values, tuple) and len(values) > MAX_GRID_VALUES:
        refuse(f": {len(values)} values; expected at most {MAX_GRID_VALUES}",
               f": {len(values)} values; expected at most {MAX_GRID_VALUES}")
    if not isinstance(values, tuple) or not values or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                                          for v in values):
        refuse(f" = {values!r}: expected 1..{MAX_GRID_VALUES} finite numbers", f" = {shown}: expected numbers")
    for v in values:
        if not math.isfinite(v) or v > hi or v < lo or (lo_open and v == lo) or (hi_open and v == hi):
            refuse(f" = {values!r}: " + (f"each must be < {hi:g}{in_unit}" if v == hi else
                                          f"expected 1..{MAX_GRID_VALUES} finite numbers in "
                                          f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"),
                   f" = {v:g}: expected values in {valid}")
    if len(set(values)) != len(values):
        refuse(f" = {values!r}: values repeat", f" = {shown}: values repeat")


@dataclass(frozen=True)
class ClassicalConfig:
    """Settings of the classical study; units in the names. Validated on construction. The
    fields' metadata are the options of ``ankle-design classical`` (:mod:`studies.command`).

    Valid: 1..60 distinct ``swings_deg`` in (0, 180) and ``time_ratios`` in [1, 5]
    (formulation.time_ratio.MAX_TIME_RATIO); ``points`` in 8..3600 (the NLP grid; any even
    grid holds theta2 = 0 and 180 deg, where the transmission angle's extremes lie, so 72 is
    exact for this objective); ``starts`` in 1..100; the box and ``ground_mm`` as
    ProblemConfig takes them. ``jobs`` and ``scheduler`` say where the cases run
    (:mod:`studies.engine`) and change no record.
    """

    swings_deg: tuple[float, ...] = field(default=tuple(float(v) for v in range(30, 121, 10)), metadata=cli(Option(
        "--swings-deg", f"rocker swings, deg, each in (0, 180), at most {MAX_GRID_VALUES} (default: 30 to 120 in "
        "steps of 10)", metavar="DEG", nargs="+", type=finite_float)))
    time_ratios: tuple[float, ...] = field(default=tuple(round(1.0 + 0.05 * k, 2) for k in range(11)), metadata=cli(
        Option("--time-ratios", f"time ratios, each in [1, {MAX_TIME_RATIO:g}] (slow stroke over fast stroke), at "
               f"most {MAX_GRID_VALUES} (default: 1 to 1.5 in steps of 0.05)", metavar="Q", nargs="+",
               type=finite_float)))
    ground_mm: float = field(default=100.0, metadata=cli(Option(
        "--ground-mm", "the fixed ground link, mm, inside the box (the objective is scale-free) (default: "
        "{default:g})", type=finite_float)))
    lower_mm: float = field(default=5.0, metadata=cli(Option(
        "--bounds-mm", "link-length box, mm, 0 < LO < HI <= 2000, wide enough not to bind (default: 5 1000)",
        metavar=("LO", "HI"), nargs=2, type=finite_float, fields=("lower_mm", "upper_mm"))))
    upper_mm: float = 1000.0
    points: int = field(default=72, metadata=cli(Option(
        "--points", f"crank-grid points of the NLP, 8..{MAX_POINTS} (default: {{default}})", type=int)))
    starts: int = field(default=3, metadata=cli(Option(
        "--starts", f"NLP starts per cell, members of the family spread along it, 1..{MAX_STARTS} (default: "
        "{default})", type=int)))
    solver: Literal[NLP_SOLVERS] = field(default="ipopt", metadata=cli(Option(
        "--solver", "the NLP solver (default: {default})", choices=NLP_SOLVERS)))
    jobs: int | None = None  # None: the number of cores
    scheduler: str | None = None

    def __post_init__(self):
        o = type(self).__name__
        check_grid(o, "swings_deg", self.swings_deg, 0.0, 180.0, lo_open=True, hi_open=True, unit="deg")
        check_grid(o, "time_ratios", self.time_ratios, 1.0, MAX_TIME_RATIO, lo_open=False,
                   meaning="the slow stroke's time over the fast one's, >= 1 by definition")
        for name, lo, hi in (("points", 8, MAX_POINTS), ("starts", 1, MAX_STARTS)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ValueError(f"{o}.{name} = {v!r}: expected a whole number in {lo}..{hi}")
        if self.solver not in NLP_SOLVERS:
            raise ValueError(f"{o}.solver = {self.solver!r}: expected one of {NLP_SOLVERS}")
        self.problem(80.0, 1.25, FAMILIES[0])  # the box and the ground, checked by ProblemConfig
        engine.Executor.of(self.jobs, self.scheduler)  # validates both

    @property
    def executor(self) -> engine.Executor:
        return engine.Executor.of(self.jobs, self.scheduler)

    def problem(self, swing_deg: float, time_ratio: float, stroke: str) -> ProblemConfig:
        """The NLP of one case (module docstring)."""
        return ProblemConfig(objective="transmission", points=self.points, lower_mm=self.lower_mm,
                             upper_mm=self.upper_mm, ground_mm=self.ground_mm, target_range_deg=swing_deg,
                             transmission_min_deg=0.0, transmission_max_deg=180.0, singularity_min=0.0,
                             grashof_margin_mm=0.0, time_ratio_bounds=(time_ratio, time_ratio),
                             slow_stroke=stroke)


#: The config's fields that only pick which cases are planned (a case names its swing and
#: time ratio), so they are not part of a record's settings key; nor are ``jobs`` and
#: ``scheduler`` (:data:`~studies.engine.provenance.WHERE_CASES_RUN`).
NOT_IN_SETTINGS_KEY = ("swings_deg", "time_ratios")


def settings_key(config: ClassicalConfig) -> str:
    """What a record depends on besides its case: the NLP's settings (not the grid, which
    only picks cases, nor where they run)."""
    return config_digest(config, NOT_IN_SETTINGS_KEY)


@dataclass(frozen=True)
class Case:
    swing_deg: float
    time_ratio: float
    stroke: str  # a family, or UNIT at Q = 1

    @property
    def name(self) -> str:
        return f"swing{self.swing_deg:g}-q{self.time_ratio:.4f}-{self.stroke}"


def plan(config: ClassicalConfig) -> list[Case]:
    """Every case, swing by swing, time ratio by time ratio."""
    cases = []
    for swing in config.swings_deg:
        for q in config.time_ratios:
            strokes = (UNIT,) if q == 1.0 else FAMILIES
            cases.extend(Case(float(swing), float(q), s) for s in strokes)
    return cases


def case_cost(case: Case, config: ClassicalConfig) -> float:
    """Rough seconds (the work's order only): the closed form is free, an NLP case its starts."""
    return 0.0 if case.stroke == UNIT else 0.05 * config.starts * config.points / 72


#: members of the family sampled along its free parameter; a family none of whose members is
#: found at the first count is sampled again at the second before it counts as empty
FAMILY_SAMPLES = (256, 8192)


def family_starts(case: Case, config: ClassicalConfig):
    """(starts in mm, members found): ``config.starts`` members of the family spread along
    it, scaled to the ground, inside the box (none: the family has no crank-rocker there)."""
    import numpy as np

    from formulation.time_ratio import dead_centre_family

    for count in FAMILY_SAMPLES:
        members = config.ground_mm * dead_centre_family(math.radians(case.swing_deg), case.time_ratio,
                                                        case.stroke, count)
        inside = members[np.all((members >= config.lower_mm) & (members <= config.upper_mm), axis=1)]
        if len(inside):
            break
    picked = np.unique(np.linspace(0, len(inside) - 1, config.starts).round().astype(int)) if len(inside) else []
    return inside[picked], len(inside)


def solve_case(case: Case, config: ClassicalConfig, cache: dict) -> dict:
    """One cell of the chart, JSON-ready: the limit at Q = 1; else the best verified design
    of the NLP from the family's members (its DesignResult without the multipliers, whether
    a length lies on the box), or, when the construction finds no member of the family in
    the box, that there is none (the NLP has nothing to start from)."""
    if case.stroke == UNIT:
        return {"kind": "limit", "deviation_deg": unit_time_ratio_deviation_limit_deg(case.swing_deg),
                "attained": False, "success": False, "lengths_mm": None}
    starts, members = family_starts(case, config)
    if members == 0:
        return {"kind": "none", "deviation_deg": None, "attained": False, "success": False, "lengths_mm": None,
                "status": "no_crank_rocker", "family_members": 0}
    from ..nlp_solvers import process_solvers

    problem = config.problem(case.swing_deg, case.time_ratio, case.stroke)
    solver = cache.setdefault("solvers", process_solvers()).get(problem, config.solver)
    results = [solver.solve(x0, config=problem, design=KINEMATIC_DESIGN) for x0 in starts]
    ok = [r for r in results if r.success]
    best = min(ok, key=lambda r: r.fun) if ok else min(results, key=lambda r: r.max_violation)
    d = best.to_dict()
    d["extra"] = {k: v for k, v in d.get("extra", {}).items() if k not in ("lam_g", "lam_x", "x_opt")}
    on_box = [name for name, v in zip(("ground", "crank", "coupler", "rocker"), best.x)
              if min(abs(v - config.lower_mm), abs(v - config.upper_mm)) <= BOX_TOLERANCE_MM]
    d.update(kind="nlp", deviation_deg=best.fun if best.success else None, attained=best.success,
             family_members=members, starts=len(starts), successful_starts=len(ok), on_box=on_box)
    return d


def run_study(config: ClassicalConfig, out_dir, progress: bool = False) -> engine.Outcome:
    """Run every unfinished case on ``config.executor`` (records in ``out_dir/records``)."""
    return engine.run(__name__, config, out_dir, config.executor, progress=progress)


# --- the reproduce section --------------------------------------------------------------------------

#: the coarse grid of ``reproduce --quick``: the corners and the middle of the chart
QUICK_SWINGS_DEG = (30.0, 75.0, 120.0)
QUICK_TIME_RATIOS = (1.0, 1.25, 1.5)


def reproduce_study(rconfig, out_dir) -> tuple[str, ClassicalConfig, Path]:
    """The study ``ankle-design reproduce``'s "classical" runs: (module, its config, its
    directory); with --quick a coarse grid (in this process unless ``jobs`` says otherwise)."""
    grid = dict(swings_deg=QUICK_SWINGS_DEG, time_ratios=QUICK_TIME_RATIOS) if rconfig.quick else {}
    config = ClassicalConfig(**grid, jobs=rconfig.study_jobs, scheduler=rconfig.scheduler)
    return __name__, config, Path(out_dir) / "data" / "classical"


def reproduce_section(ctx) -> None:
    """``ankle-design reproduce``'s "classical": the study (records under data/classical/),
    tables/classical.tex, tables/classical_example.tex and figures/classical_chart
    (:func:`studies.classical.outputs.write_section`)."""
    from .outputs import write_section

    config, data_dir = reproduce_study(ctx.config, ctx.out_dir)[1:]
    data_dir.mkdir(parents=True, exist_ok=True)
    outcome = ctx.prefetched(__name__) or run_study(config, data_dir)
    write_section(ctx, outcome, config, data_dir)
