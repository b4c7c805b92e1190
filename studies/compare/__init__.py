"""`ankle-design compare`: the NLP (IPOPT from generated starts) against differential
evolution on the same problems, over K seeds, in the same run.

This module is the study the engine runs (:mod:`studies.engine`, by the name
``studies.compare``): its config, its cases, their solve. The rest of the package:
:mod:`~studies.compare.summary` (records -> rows, findings, headline; pure),
:mod:`~studies.compare.outputs` (CSV, LaTeX tables, figures, summary.json, the reproduce
section's outputs) and :mod:`~studies.compare.cli` (the ``ankle-design compare`` options).

Built as plan -> run -> records -> report:

* **plan** (:func:`plan`): one :class:`Case` per (objective, solver, seed). For every
  objective of :data:`formulation.problem.OBJECTIVES`: ``ipopt`` (best of
  ``ipopt_starts`` generated crank-rocker starts, :func:`solvers.multistart.best_of_starts`)
  and ``de`` (:func:`solvers.de.solve_de`) for each seed, and one ``ipopt-band`` case: IPOPT
  allowed DE's rocker-range band (best of the targets ``target * (1 -+ band)``), the
  reference that tells a DE gain bought by the band from a better point IPOPT missed. For
  the ``paper`` objective also the paper's own DE (``de-paper-printed``,
  ``de-paper-intended``, :func:`solvers.de.solve_paper_de`) per seed.
* **run** (:func:`run_study`): each case writes ``records/<case>.json`` atomically; a rerun skips
  every case whose record is complete and was made with the same settings (so an
  interrupted study resumes). ``jobs``/``scheduler`` say where the cases run.
* **records**: the case, the settings, the :class:`~solvers.result.DesignResult` (without
  IPOPT's multipliers), versions, the verification of every design on the fine grid.
* **report** (:func:`studies.compare.summary.aggregate`, pure;
  :func:`studies.compare.outputs.write_outputs`): ``cases.csv``, ``summary.json`` with the
  findings, ``nlp_vs_de.tex`` (:mod:`studies.reporting.latex`), the designs
  (:func:`studies.reporting.figures.plot_designs`) and objective against wall time.

Scale. ``paper``, ``transmission`` and ``torque`` are invariant under a uniform scaling of
the linkage (formulation/problem.py), so without a fixed scale their optima are families of
similar linkages and the distance between two solvers' designs says nothing. The study
therefore fixes the ground link at the paper's 280 mm by default (``ground_mm``; ``None``
frees it), for every objective and solver, and says so in its outputs.

Counting. ``nfev`` is each solver's own count: IPOPT's objective evaluations
(``n_call_nlp_f``, summed over its starts; every iteration also evaluates the constraints
and derivatives), DE's individuals whose whole-cycle model was evaluated. Wall times are the
solvers' own (IPOPT: the sum over its starts, not the one-off build, recorded apart).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from formulation.design import Design
from formulation.problem import MAX_POINTS, OBJECTIVE_UNITS, OBJECTIVES, ProblemConfig

from .. import engine
from ..command import Option, cli, length_or_free
from ..nlp_solvers import ProcessSolvers, process_solvers
from ..engine.provenance import config_digest
from ..validate import MAX_SEED, MAX_SEEDS, MAX_STARTS, finite_float

SOLVER_IPOPT, SOLVER_DE, SOLVER_BAND = "ipopt", "de", "ipopt-band"
SOLVER_EXCHANGE = "ipopt-exchange"
PAPER_SOLVERS = ("de-paper-printed", "de-paper-intended")
SOLVER_ORDER = (SOLVER_IPOPT, SOLVER_EXCHANGE, SOLVER_BAND, SOLVER_DE, *PAPER_SOLVERS)
UNITS = OBJECTIVE_UNITS
RECORDS_DIR = engine.RECORDS_DIR
MAX_DE_MAXITER = 100_000  # DE generations; with the default tol DE stops after a few hundred
MAX_DE_POPSIZE = 100  # scipy's popsize: individuals = popsize * 4 lengths


@dataclass(frozen=True)
class CompareConfig(engine.RunsOnExecutor):
    """Settings of the comparison; units in the names. Validated on construction. The fields'
    metadata are the options of ``ankle-design compare`` (:mod:`studies.command`).

    Valid: 1..``MAX_SEEDS`` (100) distinct ``seeds`` in 0..2**32 - 1 (a ``range`` of them is
    taken as its tuple); ``points`` in 8..3600
    (formulation.problem.MAX_POINTS, the NLP grid, whose build grows with it);
    ``ipopt_starts`` in 1..100; ``de_maxiter`` in 1..100 000; ``de_popsize`` in 5..100;
    ``de_tol`` in [0, 1]; ``de_seeds`` (none: every seed) in 1..len(seeds): DE (ours, the
    ``de`` rows) runs on the first ``de_seeds`` seeds only, a DE seed costing seconds where an
    IPOPT seed costs a tenth of one. Each count is bounded, not their product: the run grows with
    seeds x objectives x starts x points (docs/COMMANDS.md, "Limits"). ``design`` is the device (the
    TOML file's ``[design]`` table). ``jobs`` (local processes, default the number of cores)
    and ``scheduler`` (a Dask scheduler's address) say where the cases run
    (:mod:`studies.engine`) and change no record.
    """

    seeds: tuple[int, ...] = field(default=tuple(range(10)), metadata=cli(Option(
        "--seeds", f"seeds 0..K-1 for DE and the IPOPT start generator, K in 1..{MAX_SEEDS} (default: 10)",
        metavar="K", type=int, parse=lambda k, _: range(k))))
    objectives: tuple[str, ...] = field(default=OBJECTIVES, metadata=cli(Option(
        "--objectives", "objectives to compare (default: all)", nargs="+", choices=OBJECTIVES)))
    ground_mm: float | None = field(default=280.0, metadata=cli(Option(
        "--ground-mm", "fixed ground link, mm, in 100..300 (the length box), or 'free' (default: {default}, the "
        "paper's)", metavar="MM|free", parse=length_or_free)))
    points: int = field(default=360, metadata=cli(Option(
        "--points", f"crank-grid points, 8..{MAX_POINTS} (the NLP grid) (default: {{default}})", type=int)))
    ipopt_starts: int = field(default=8, metadata=cli(Option(
        "--starts", f"IPOPT: generated starts per seed, 1..{MAX_STARTS} (default: {{default}})", type=int)))
    de_maxiter: int = field(default=3000, metadata=cli(Option(
        "--de-maxiter", f"DE generations, 1..{MAX_DE_MAXITER} (default: {{default}})", type=int)))
    de_tol: float = field(default=1e-8, metadata=cli(Option(
        "--de-tol", "DE relative tolerance, in [0, 1] (default: {default:g})", type=finite_float)))
    de_popsize: int = 15
    paper_readings: bool = field(default=True, metadata=cli(Option(
        "--no-paper-readings", "leave out the paper's DE (printed and intended pseudo-objective)", const=False)))
    band_reference: bool = True
    exchange: bool = True  # also the constraint-exchange IPOPT solver, same starts
    design: Design = field(default_factory=Design)
    jobs: int | None = None  # None: the number of cores
    scheduler: str | None = None
    de_seeds: int | None = None  # DE (ours) on the first de_seeds seeds only; None: on every seed

    def __post_init__(self):
        o = type(self).__name__
        if isinstance(self.seeds, range) and 1 <= len(self.seeds) <= MAX_SEEDS:  # the first K seeds
            object.__setattr__(self, "seeds", tuple(self.seeds))
        if (not isinstance(self.seeds, tuple) or not 1 <= len(self.seeds) <= MAX_SEEDS
                or any(isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED for s in self.seeds)):
            raise ValueError(f"{o}.seeds = {self.seeds!r}: expected 1..{MAX_SEEDS} seeds, whole numbers in 0..{MAX_SEED}")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"{o}.seeds = {self.seeds!r}: seeds repeat")
        if not self.objectives or any(ob not in OBJECTIVES for ob in self.objectives):
            raise ValueError(f"{o}.objectives = {self.objectives!r}: expected some of {OBJECTIVES}")
        for name, lo, hi in (("points", 8, MAX_POINTS), ("ipopt_starts", 1, MAX_STARTS),
                             ("de_maxiter", 1, MAX_DE_MAXITER), ("de_popsize", 5, MAX_DE_POPSIZE)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ValueError(f"{o}.{name} = {v!r}: expected a whole number in {lo}..{hi}")
        if not (isinstance(self.de_tol, (int, float)) and not isinstance(self.de_tol, bool)
                and math.isfinite(self.de_tol) and 0 <= self.de_tol <= 1):
            raise ValueError(f"{o}.de_tol = {self.de_tol!r}: expected a finite number in [0, 1]")
        if self.de_seeds is not None and (isinstance(self.de_seeds, bool) or not isinstance(self.de_seeds, int)
                                          or not 1 <= self.de_seeds <= len(self.seeds)):
            raise ValueError(f"{o}.de_seeds = {self.de_seeds!r}: expected a whole number in 1..{len(self.seeds)} "
                             "(the number of seeds) or none")
        if self.ground_mm is not None:
            ProblemConfig(ground_mm=self.ground_mm)  # raises naming ground_mm when out of the box
        if not isinstance(self.design, Design):
            raise ValueError(f"{o}.design = {self.design!r}: expected a Design")
        self.executor  # validates jobs and scheduler

    def problem(self, objective: str) -> ProblemConfig:
        return ProblemConfig(objective=objective, points=self.points, ground_mm=self.ground_mm)


#: The config's fields that only pick which cases are planned (each case names its objective,
#: solver and seed; ``de_seeds``: the seeds DE runs on), so they are not part of a record's
#: settings key; nor are ``jobs`` and ``scheduler`` (where the cases run,
#: :data:`studies.engine.provenance.WHERE_CASES_RUN`).
NOT_IN_SETTINGS_KEY = ("seeds", "objectives", "de_seeds")


def settings_key(config: CompareConfig) -> str:
    """What a record depends on: the settings but :data:`NOT_IN_SETTINGS_KEY` and where the
    cases run, the device data included. A rerun reuses a record only when its key matches
    (and the code is the same)."""
    return config_digest(config, NOT_IN_SETTINGS_KEY)


@dataclass(frozen=True)
class Case:
    objective: str
    solver: str
    seed: int

    @property
    def name(self) -> str:
        return f"{self.objective}-{self.solver}-seed{self.seed}"


def plan(config: CompareConfig) -> list[Case]:
    """Every case of the study, in run order (grouped by objective)."""
    cases = []
    de_seeds = set(config.seeds[:config.de_seeds])
    for objective in config.objectives:
        for seed in config.seeds:
            cases.append(Case(objective, SOLVER_IPOPT, seed))
            if config.exchange:
                cases.append(Case(objective, SOLVER_EXCHANGE, seed))
            if seed in de_seeds:
                cases.append(Case(objective, SOLVER_DE, seed))
        if config.band_reference:
            cases.append(Case(objective, SOLVER_BAND, config.seeds[0]))
        if objective == "paper" and config.paper_readings:
            for solver in PAPER_SOLVERS:
                cases.extend(Case(objective, solver, seed) for seed in config.seeds)
    return cases


# --- run: one case on the study engine ----------------------------------------------------------------

def solve_result(case: Case, config: CompareConfig, solvers: ProcessSolvers):
    """The DesignResult of one case (never raises for a failed solve)."""
    from solvers import de
    from solvers.multistart import best_of_starts
    from solvers.verify import verify

    problem, design = config.problem(case.objective), config.design
    if case.solver == SOLVER_IPOPT:
        return best_of_starts(solvers.get(problem, SOLVER_IPOPT), problem, design, seed=case.seed,
                              n_starts=config.ipopt_starts)
    if case.solver == SOLVER_EXCHANGE:
        return best_of_starts(solvers.get(problem, SOLVER_EXCHANGE), problem, design, seed=case.seed,
                              n_starts=config.ipopt_starts)
    if case.solver == SOLVER_DE:
        return de.solve_de(problem, design, seed=case.seed, maxiter=config.de_maxiter,
                           tol=config.de_tol, popsize=config.de_popsize)
    if case.solver in PAPER_SOLVERS:
        return de.solve_paper_de(case.solver.rsplit("-", 1)[1], problem, design, seed=case.seed,
                                 maxiter=config.de_maxiter, tol=config.de_tol)
    if case.solver == SOLVER_BAND:
        band = de.RANGE_BAND
        tries = []
        for sign in (-1.0, 1.0):
            relaxed = dataclasses.replace(problem, target_range_deg=problem.target_range_deg * (1 + sign * band))
            r = best_of_starts(solvers.get(problem, SOLVER_IPOPT), relaxed, design, seed=case.seed,
                               n_starts=config.ipopt_starts)
            check = verify(r.x, problem, design)  # against the exact target, like DE's designs
            tries.append(dataclasses.replace(
                r, solver=SOLVER_BAND, fun=check.fun, success=r.converged and check.feasible,
                max_violation=check.max_violation, rocker_range_deg=check.rocker_range_deg,
                extra={**r.extra, "relaxed_target_deg": relaxed.target_range_deg, "range_band": band}))
        ok = [t for t in tries if t.success]
        best = min(ok, key=lambda t: t.fun) if ok else tries[0]
        return dataclasses.replace(best, wall_time_s=sum(t.wall_time_s for t in tries),
                                   nfev=sum(t.nfev for t in tries))
    raise ValueError(f"case.solver = {case.solver!r}: expected one of {SOLVER_ORDER}")


#: Rough seconds per case at the reproduce settings (360 angles, 4 starts, DE at tol 1e-8),
#: measured on the 2-core machine; only the order in which the engine hands cases out
#: depends on them (longest first), never a record.
CASE_COST_S = {SOLVER_IPOPT: 1.5, SOLVER_EXCHANGE: 0.3, SOLVER_BAND: 4.0, SOLVER_DE: 1.6,
               "de-paper-printed": 0.3, "de-paper-intended": 0.1}
OBJECTIVE_COST = {"compact": 1.5, "paper": 0.6, "torque": 1.2, "transmission": 0.8}


def case_cost(case: Case, config: CompareConfig) -> float:
    """The engine's estimate of a case's seconds (:data:`CASE_COST_S`), for the order of
    the work: IPOPT's grows with its starts and the grid, DE's with its generations."""
    base = CASE_COST_S.get(case.solver, 1.0)
    if case.solver in (SOLVER_IPOPT, SOLVER_EXCHANGE, SOLVER_BAND):
        return base * OBJECTIVE_COST.get(case.objective, 1.0) * config.ipopt_starts / 4 * config.points / 360
    return base * config.points / 360 * min(config.de_maxiter, 500) / 500


def solve_case(case: Case, config: CompareConfig, cache: dict) -> dict:
    """The study engine's entry (:mod:`studies.engine`): one case's DesignResult, JSON-ready
    (without IPOPT's multipliers), and the one-off build time of the IPOPT solver it used.
    The solvers are built once per structure and worker process (:func:`process_solvers`)."""
    solvers = cache.setdefault("solvers", process_solvers())
    d = solve_result(case, config, solvers).to_dict()
    d["extra"] = {k: v for k, v in d.get("extra", {}).items() if k not in ("lam_g", "lam_x")}
    d["ipopt_build_time_s"] = solvers.build_time_s.get(config.problem(case.objective).structure_key())
    return d


def run_study(config: CompareConfig, out_dir, progress: bool = False) -> engine.Outcome:
    """Run every unfinished case on ``config.executor`` (records in ``out_dir/records``)."""
    return engine.run(__name__, config, out_dir, config.executor, progress=progress)


# --- the reproduce section --------------------------------------------------------------------------

#: DE (ours) in the reproduce job: its first seeds only (every IPOPT seed and the paper's DE
#: readings run on all of them). A DE seed costs 2-3 s of the job's minute where an IPOPT
#: seed costs 0.2 s, and every DE seed has reached the same optimum (BENCHMARKS.md, "The main
#: job": 3 of 3 verified bound the success rate's 95 % Wilson interval at 44-100 %, 10 of 10 at 72-100 %).
REPRODUCE_DE_SEEDS = 3


def reproduce_study(rconfig, out_dir) -> tuple[str, CompareConfig, Path]:
    """The study ``ankle-design reproduce``'s "nlp_vs_de" runs: (module, its config, its
    directory), the reproduce grid and seeds (fewer with --quick)."""
    quick = rconfig.quick
    seeds = tuple(rconfig.active_seeds)
    config = CompareConfig(seeds=seeds, points=rconfig.grid_points,
                           ipopt_starts=2 if quick else 4, de_maxiter=1000 if quick else 3000,
                           de_tol=1e-6 if quick else 1e-8, de_popsize=10 if quick else 15,
                           design=rconfig.design, jobs=rconfig.study_jobs, scheduler=rconfig.scheduler,
                           de_seeds=None if quick or len(seeds) <= REPRODUCE_DE_SEEDS else REPRODUCE_DE_SEEDS)
    return __name__, config, Path(out_dir) / "data" / "nlp_vs_de"


def reproduce_section(ctx) -> None:
    """``ankle-design reproduce``'s "nlp_vs_de": the study at the reproduce grid and seeds
    (fewer with --quick), records under data/nlp_vs_de/, tables/nlp_vs_de.tex, figures/designs
    (:func:`studies.compare.outputs.write_section`)."""
    from .outputs import write_section

    config, data_dir = reproduce_study(ctx.config, ctx.out_dir)[1:]
    data_dir.mkdir(parents=True, exist_ok=True)
    outcome = ctx.prefetched(__name__) or run_study(config, data_dir)
    ctx.shared[("outcome", __name__)] = outcome  # the DE runs the robustness section reads too
    write_section(ctx, outcome, config, data_dir)
