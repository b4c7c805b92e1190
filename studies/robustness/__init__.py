"""`ankle-design robustness`: how reliably does each solver find a verified optimum?

For every objective x solver x problem variant x start generator, K cases: the NLP solvers
(``ipopt``, ``sqp``, ``ipopt-exchange``, ``sqp-exchange``) from K generated starts (:func:`solvers.starts.generated_starts`:
Sobol points in the length box by default, uniform points, perturbations of the paper's
design, or linkages that are not crank-rockers), DE (``de``) and, for the ``paper``
objective, the paper's DE in both readings (``de-paper-printed``, ``de-paper-intended``)
from K seeds. Every case is one record of the study engine (:mod:`studies.engine`), so a
study resumes where it was stopped and runs in this process, in local processes or on a
Dask cluster with the same records.

Per (objective, solver, variant, generator) :func:`aggregate` reports the starts, how many
ended verified (``success``: converged and feasible on the 0.01 deg grid), the success rate
with its 95 % Wilson interval, the best objective and design, the distinct verified optima
(:func:`cluster_optima`: designs within ``cluster_tol_mm``, 1 mm by default, of a better one
are the same optimum; with the ground link free the scale-invariant objectives are compared in shape,
scaled to r1 = 280 mm), the solver's status counts of the failures, and iterations and
wall time (median and 90th percentile). A row without a verified design says so and gives
the smallest violation found; it never offers a design.

The package: this module is the study (config, plan, one case, run on the engine);
:mod:`.summary` the records summarised, :mod:`.outputs` the files written and the reproduce
section, :mod:`.cli` the subcommand.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from formulation.design import Design
from formulation.problem import ALL_OBJECTIVES, OBJECTIVE_UNITS, OBJECTIVES, ProblemConfig
from solvers.registry import NLP_SOLVERS  # ipopt, sqp, ipopt-exchange, sqp-exchange (lazy imports)

from .. import engine
from ..command import Option, cli
from ..nlp_solvers import process_solvers
from ..engine.provenance import WHERE_CASES_RUN, settings_digest
from solvers.json_data import jsonable
from ..validate import finite_float

PAPER_SOLVERS = ("de-paper-printed", "de-paper-intended")
SOLVERS = (*NLP_SOLVERS, "de", *PAPER_SOLVERS)
GENERATORS = ("sobol", "uniform", "paper-perturbed", "non-crank-rocker")
DE_GENERATOR = "seeds"  # DE draws its own population from the case's seed
SCALE_INVARIANT = ("paper", "transmission", "torque", "smoothness", "speed")
UNITS = OBJECTIVE_UNITS
SHAPE_GROUND_MM = 280.0
MAX_STARTS = 100_000
_NAME = re.compile(r"^[A-Za-z0-9_.+]+$")


@dataclass(frozen=True)
class Variant:
    """One problem variant: the rocker swing, the transmission limits, the length box, the
    ground link (fixed, mm, or None: free), the crank grid of the NLP, and the time ratio
    asked for (``time_ratio_bounds`` (LO, HI) and ``slow_stroke``, as ProblemConfig's; None:
    free)."""

    name: str = "baseline"
    target_range_deg: float = 80.0
    transmission_min_deg: float = 30.0
    transmission_max_deg: float = 150.0
    lower_mm: float = 100.0
    upper_mm: float = 300.0
    ground_mm: float | None = 280.0
    points: int = 360
    time_ratio_bounds: tuple[float, float] | None = None
    slow_stroke: Literal["either", "with-crank", "against-crank"] = "either"

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"Variant.name = {self.name!r}: expected letters, digits, '_', '.' or '+' "
                             "(it names the record files)")
        self.problem("compact")  # ProblemConfig validates every value, naming the field

    def problem(self, objective: str) -> ProblemConfig:
        return ProblemConfig(objective=objective, target_range_deg=self.target_range_deg,
                             transmission_min_deg=self.transmission_min_deg,
                             transmission_max_deg=self.transmission_max_deg, lower_mm=self.lower_mm,
                             upper_mm=self.upper_mm, ground_mm=self.ground_mm, points=self.points,
                             time_ratio_bounds=self.time_ratio_bounds, slow_stroke=self.slow_stroke)


def _whole(owner, name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{owner}.{name} = {value!r}: expected a whole number in {lo}..{hi}")


def _subset(owner, name, values, allowed):
    if not values or any(v not in allowed for v in values) or len(set(values)) != len(values):
        raise ValueError(f"{owner}.{name} = {values!r}: expected distinct values from {allowed}")


def _variants_of_targets(targets, current) -> tuple:
    """``--target-range-deg``: one variant per target swing, the rest as the first variant's."""
    first = current["variants"][0]
    return tuple(dataclasses.replace(first, name=f"target{t:g}", target_range_deg=t) for t in targets)


@dataclass(frozen=True)
class RobustnessConfig(engine.RunsOnExecutor):
    """Settings of the robustness study; units in the names. Validated on construction. The
    fields' metadata are the options of ``ankle-design robustness`` (:mod:`studies.command`).

    ``starts`` is K, the cases per (objective, solver, variant, generator); ``de_starts``
    (default: ``starts``) the seeds of each DE row, which cost seconds where a start of the
    NLP costs tens of milliseconds. ``seed`` seeds the start generators (the same starts
    for every objective and solver) and is the first DE seed. ``jobs`` and ``scheduler``
    say where the cases run and do not change a record.
    """

    objectives: tuple[str, ...] = field(default=OBJECTIVES, metadata=cli(Option(
        "--objectives", "objectives (default: paper, transmission, torque, compact; smoothness and speed when named)",
        nargs="+", choices=ALL_OBJECTIVES)))
    solvers: tuple[str, ...] = field(default=SOLVERS, metadata=cli(Option(
        "--solvers", "solvers (default: all; the paper's DE only runs on the paper objective)", nargs="+",
        choices=SOLVERS)))
    starts: int = field(default=20, metadata=cli(Option(
        "--starts", f"K, starts per row (default: {{default}}; at most {MAX_STARTS})", type=int)))
    de_starts: int | None = field(default=None, metadata=cli(Option(
        "--de-starts", "DE seeds per row (default: --starts)", type=int)))
    seed: int = field(default=0, metadata=cli(Option(
        "--seed", "seed of the start generators, first DE seed (default: {default})", type=int)))
    generators: tuple[str, ...] = field(default=("sobol",), metadata=cli(Option(
        "--generators", "how the NLP's starts are drawn (default: sobol)", nargs="+", choices=GENERATORS)))
    # --target-range-deg first: --points then sets the grid of every variant, those it made too
    variants: tuple[Variant, ...] = field(default=(Variant(),), metadata=cli(
        Option("--target-range-deg", "one variant per target swing, the other settings as the first variant's "
               "(default: 80)", metavar="DEG", nargs="+", type=finite_float, parse=_variants_of_targets),
        Option("--points", f"crank-grid points of every variant (default: {Variant().points})", type=int,
               parse=lambda points, current: tuple(dataclasses.replace(v, points=points)
                                                   for v in current["variants"]))))
    perturbation_mm: float = 10.0
    cluster_tol_mm: float = 1.0
    de_maxiter: int = 1000
    de_tol: float = 1e-6
    de_popsize: int = 15
    design: Design = field(default_factory=Design)
    jobs: int | None = None  # None: the number of cores
    scheduler: str | None = None

    def __post_init__(self):
        o = type(self).__name__
        _subset(o, "objectives", self.objectives, ALL_OBJECTIVES)
        _subset(o, "solvers", self.solvers, SOLVERS)
        _subset(o, "generators", self.generators, GENERATORS)
        _whole(o, "starts", self.starts, 1, MAX_STARTS)
        if self.de_starts is not None:
            _whole(o, "de_starts", self.de_starts, 1, MAX_STARTS)
        _whole(o, "seed", self.seed, 0, 2**32 - 1)
        _whole(o, "de_maxiter", self.de_maxiter, 1, 100_000)
        _whole(o, "de_popsize", self.de_popsize, 5, 1000)
        if not self.variants or any(not isinstance(v, Variant) for v in self.variants):
            raise ValueError(f"{o}.variants = {self.variants!r}: expected a non-empty list of Variant")
        names = [v.name for v in self.variants]
        if len(set(names)) != len(names):
            raise ValueError(f"{o}.variants: names repeat ({names})")
        for name in ("perturbation_mm", "cluster_tol_mm", "de_tol"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{o}.{name} = {v!r}: expected a finite number >= 0")
        if not isinstance(self.design, Design):
            raise ValueError(f"{o}.design = {self.design!r}: expected a Design")
        self.executor  # validates jobs and scheduler

    def k(self, solver: str) -> int:
        return self.starts if solver in NLP_SOLVERS else (self.de_starts or self.starts)


@dataclass(frozen=True)
class Case:
    objective: str
    solver: str
    variant: str
    generator: str
    index: int
    seed: int
    x0_mm: tuple | None = None  # NLP: the start; DE: None

    @property
    def name(self) -> str:
        return f"{self.objective}-{self.solver}-{self.variant}-{self.generator}-{self.index:05d}"


# --- plan ------------------------------------------------------------------------------------------

def _starts(config: RobustnessConfig, variant: Variant, generator: str) -> list[tuple]:
    from solvers.starts import generated_starts

    x = generated_starts(generator, config.starts, variant.problem("compact"), seed=config.seed,
                         perturbation_mm=config.perturbation_mm)
    return [tuple(round(float(v), 9) for v in row) for row in x]


def plan(config: RobustnessConfig) -> list[Case]:
    """Every case, grouped by objective, solver, variant and generator."""
    cases = []
    starts = {(v.name, g): _starts(config, v, g) for v in config.variants for g in config.generators
              if any(s in NLP_SOLVERS for s in config.solvers)}
    for objective in config.objectives:
        for solver in config.solvers:
            if solver in PAPER_SOLVERS and objective != "paper":
                continue
            for variant in config.variants:
                if solver in NLP_SOLVERS:
                    for generator in config.generators:
                        cases += [Case(objective, solver, variant.name, generator, i, config.seed, x0)
                                  for i, x0 in enumerate(starts[(variant.name, generator)])]
                else:
                    cases += [Case(objective, solver, variant.name, DE_GENERATOR, i, config.seed + i)
                              for i in range(config.k(solver))]
    return cases


#: The config's fields that only pick which cases are planned (a case names its objective,
#: solver, variant, generator, index, seed and start), so they are not part of a record's
#: settings key; nor are ``jobs`` and ``scheduler`` (:data:`~studies.engine.provenance.WHERE_CASES_RUN`).
NOT_IN_SETTINGS_KEY = ("objectives", "solvers", "starts", "de_starts", "generators")


def settings_key(config: RobustnessConfig) -> str:
    """What a case's result depends on besides the case: the solver settings and the device
    (not :data:`NOT_IN_SETTINGS_KEY`, nor where the cases run); the variants in name order."""
    d = jsonable(dataclasses.asdict(config))
    for k in (*NOT_IN_SETTINGS_KEY, *WHERE_CASES_RUN):
        d.pop(k)
    d["variants"] = sorted(d["variants"], key=lambda v: v["name"])
    return settings_digest(d)


# --- one case --------------------------------------------------------------------------------------

RESULT_FIELDS = ("x", "x0", "fun", "success", "converged", "status", "message", "nit", "nfev",
                 "max_violation", "rocker_range_deg", "transmission_angle_extremes_deg", "wall_time_s", "seed")


def variant_named(config: RobustnessConfig, name: str) -> Variant:
    return next(v for v in config.variants if v.name == name)


def solve_case(case: Case, config: RobustnessConfig, cache: dict) -> dict:
    """One start (NLP) or one seed (DE); the solver's DesignResult, JSON-ready. The NLP is
    built once per structure and process (``cache``, from the process's solvers that compare
    uses too) and re-solved with the variant's parameters."""
    problem = variant_named(config, case.variant).problem(case.objective)
    if case.solver in NLP_SOLVERS:
        slot = (case.solver, problem.structure_key())
        if slot not in cache:  # the process's solvers, shared with compare (one build for both)
            cache[slot] = process_solvers().get(problem, name=case.solver)
        result = cache[slot].solve(np.asarray(case.x0_mm), config=problem, design=config.design,
                                   seed=case.seed)
    else:
        from solvers import de

        if case.solver == "de":
            result = de.solve_de(problem, config.design, seed=case.seed, maxiter=config.de_maxiter,
                                 tol=config.de_tol, popsize=config.de_popsize)
        else:
            result = de.solve_paper_de(case.solver.rsplit("-", 1)[1], problem, config.design, seed=case.seed,
                                       maxiter=config.de_maxiter, tol=config.de_tol)
    d = result.to_dict()
    return {k: d[k] for k in RESULT_FIELDS}


#: Rough seconds per case (one start of the NLP, one DE seed at 1000 generations, 360 angles),
#: measured on the 2-core machine; only the order in which the engine hands cases out depends
#: on them (longest first), never a record.
CASE_COST_S = {"ipopt": 0.05, "sqp": 0.02, "ipopt-exchange": 0.02, "sqp-exchange": 0.01, "de": 1.6, "de-paper-printed": 0.3,
               "de-paper-intended": 0.1}


def case_cost(case: Case, config: RobustnessConfig) -> float:
    """The engine's estimate of a case's seconds (:data:`CASE_COST_S`), for the order of the work."""
    points = variant_named(config, case.variant).points
    scale = points / 360
    if case.solver not in NLP_SOLVERS:
        scale *= min(config.de_maxiter, 1000) / 1000
    return CASE_COST_S.get(case.solver, 1.0) * scale


def run_study(config: RobustnessConfig, out_dir, progress: bool = False) -> engine.Outcome:
    return engine.run(__name__, config, out_dir, config.executor, progress=progress)
