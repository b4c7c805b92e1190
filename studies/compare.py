"""`ankle-design compare`: the NLP (IPOPT from generated starts) against differential
evolution on the same problems, over K seeds, in the same run.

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
  interrupted study resumes). ``jobs > 1`` runs the objectives in parallel processes.
* **records**: the case, the settings, the :class:`~solvers.result.DesignResult` (without
  IPOPT's multipliers), versions, the verification of every design on the fine grid.
* **report** (:func:`aggregate`, pure; :func:`write_outputs`): ``cases.csv``,
  ``summary.json`` with the findings, ``nlp_vs_de.tex`` (:mod:`studies.latex`), the designs
  (:func:`studies.figures.plot_designs`) and objective against wall time.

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

import argparse
import csv
import dataclasses
import io
import json
import math
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from formulation.design import Design, LinkLengths
from formulation.problem import MAX_POINTS, OBJECTIVE_UNITS, OBJECTIVES, ProblemConfig

from . import engine
from .atomic import write_text
from .provenance import settings_digest, versions
from .report import jsonable
from .validate import (MAX_SEED, MAX_SEEDS, MAX_STARTS, check_count, check_range, finite_float,
                       prepare_out_dir)

SOLVER_IPOPT, SOLVER_DE, SOLVER_BAND = "ipopt", "de", "ipopt-band"
SOLVER_EXCHANGE = "ipopt-exchange"
PAPER_SOLVERS = ("de-paper-printed", "de-paper-intended")
SOLVER_ORDER = (SOLVER_IPOPT, SOLVER_EXCHANGE, SOLVER_BAND, SOLVER_DE, *PAPER_SOLVERS)
PAPER_LENGTHS_MM = tuple(LinkLengths.paper().as_mm())
UNITS = OBJECTIVE_UNITS
AGREE_RTOL = 1e-3  # DE and IPOPT "agree" when their best objectives are this close (relative)
BETTER_RTOL = 1e-6  # a difference beyond this (relative) is reported as one solver being better
RECORDS_DIR = engine.RECORDS_DIR
MAX_DE_MAXITER = 100_000  # DE generations; with the default tol DE stops after a few hundred
MAX_DE_POPSIZE = 100  # scipy's popsize: individuals = popsize * 4 lengths


@dataclass(frozen=True)
class CompareConfig:
    """Settings of the comparison; units in the names. Validated on construction.

    Valid: 1..``MAX_SEEDS`` (100) distinct ``seeds`` in 0..2**32 - 1; ``points`` in 8..3600
    (formulation.problem.MAX_POINTS, the NLP grid: about 0.2 s and 0.2 GB to build);
    ``ipopt_starts`` in 1..100; ``de_maxiter`` in 1..100 000; ``de_popsize`` in 5..100;
    ``de_tol`` in [0, 1]. Each count is bounded, not their product: the run grows with
    seeds x objectives x starts x points (README, "Limits"). ``design`` is the device (the
    TOML file's ``[design]`` table). ``jobs`` (local processes, default the number of cores)
    and ``scheduler`` (a Dask scheduler's address) say where the cases run
    (:mod:`studies.engine`) and change no record.
    """

    seeds: tuple[int, ...] = tuple(range(10))
    objectives: tuple[str, ...] = OBJECTIVES
    ground_mm: float | None = 280.0
    points: int = 360
    ipopt_starts: int = 8
    de_maxiter: int = 3000
    de_tol: float = 1e-8
    de_popsize: int = 15
    paper_readings: bool = True
    band_reference: bool = True
    exchange: bool = True  # also the constraint-exchange IPOPT solver, same starts
    design: Design = field(default_factory=Design)
    jobs: int | None = None  # None: the number of cores
    scheduler: str | None = None

    def __post_init__(self):
        o = type(self).__name__
        if (not isinstance(self.seeds, tuple) or not 1 <= len(self.seeds) <= MAX_SEEDS
                or any(isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED for s in self.seeds)):
            raise ValueError(f"{o}.seeds = {self.seeds!r}: expected 1..{MAX_SEEDS} whole numbers in 0..{MAX_SEED}")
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
        if self.ground_mm is not None:
            ProblemConfig(ground_mm=self.ground_mm)  # raises naming ground_mm when out of the box
        if not isinstance(self.design, Design):
            raise ValueError(f"{o}.design = {self.design!r}: expected a Design")
        engine.Executor.of(self.jobs, self.scheduler)  # validates both

    @property
    def executor(self) -> engine.Executor:
        return engine.Executor.of(self.jobs, self.scheduler)

    def problem(self, objective: str) -> ProblemConfig:
        return ProblemConfig(objective=objective, points=self.points, ground_mm=self.ground_mm)


def settings_key(config: CompareConfig) -> str:
    """What a record depends on: the settings (not ``seeds``/``objectives``, which only pick
    cases, nor ``jobs``/``scheduler``, which say where they run) and the device data. A
    rerun reuses a record only when its key matches (and the code is the same)."""
    d = dataclasses.asdict(config)
    for k in ("seeds", "objectives", "jobs", "scheduler"):
        d.pop(k)
    return settings_digest(d)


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
    for objective in config.objectives:
        for seed in config.seeds:
            cases.append(Case(objective, SOLVER_IPOPT, seed))
            if config.exchange:
                cases.append(Case(objective, SOLVER_EXCHANGE, seed))
            cases.append(Case(objective, SOLVER_DE, seed))
        if config.band_reference:
            cases.append(Case(objective, SOLVER_BAND, config.seeds[0]))
        if objective == "paper" and config.paper_readings:
            for solver in PAPER_SOLVERS:
                cases.extend(Case(objective, solver, seed) for seed in config.seeds)
    return cases


# --- run: one case on the study engine ----------------------------------------------------------------

class _Solvers:
    """NLP solvers (solvers.registry's names) built once per problem structure, within one
    process."""

    def __init__(self):
        self._built, self.build_time_s = {}, {}

    def get(self, problem: ProblemConfig, exchange: bool = False, name: str | None = None):
        from solvers.registry import build_solver

        name = name or (SOLVER_EXCHANGE if exchange else SOLVER_IPOPT)
        key = problem.structure_key()
        slot = (key, name)
        if slot not in self._built:
            solver = build_solver(name, problem)
            self._built[slot] = solver
            if name == SOLVER_IPOPT:
                self.build_time_s[key] = solver.build_time_s
        return self._built[slot]


def solve_result(case: Case, config: CompareConfig, solvers: _Solvers):
    """The DesignResult of one case (never raises for a failed solve)."""
    from solvers import de
    from solvers.multistart import best_of_starts
    from solvers.verify import verify

    problem, design = config.problem(case.objective), config.design
    if case.solver == SOLVER_IPOPT:
        return best_of_starts(solvers.get(problem), problem, design, seed=case.seed,
                              n_starts=config.ipopt_starts)
    if case.solver == SOLVER_EXCHANGE:
        return best_of_starts(solvers.get(problem, exchange=True), problem, design, seed=case.seed,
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
            r = best_of_starts(solvers.get(problem), relaxed, design, seed=case.seed,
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


def process_solvers() -> _Solvers:
    """The IPOPT solvers of this process, built once per structure for every study that
    solves the NLP here (compare and robustness: ``ankle-design reproduce`` runs both on
    one pool, and a worker builds each NLP once for both)."""
    return engine.process_cache("studies.nlp-solvers").setdefault("solvers", _Solvers())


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



# --- records -> report (pure) ----------------------------------------------------------------------

def _finite(v) -> float:
    return float(v) if v is not None and math.isfinite(float(v)) else math.inf


def _dist(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a, float) - np.asarray(b, float)))


def aggregate(records: Sequence[dict], config: CompareConfig) -> dict:
    """Rows per (objective, solver), the findings and the headline ratios. Pure."""
    ok = [r for r in records if r["status"] == "ok"]
    rows, findings, headline = [], [], {}
    for objective in config.objectives:
        mine = [r for r in ok if r["case"]["objective"] == objective]
        ipopt_ok = [r["result"] for r in mine if r["case"]["solver"] == SOLVER_IPOPT and r["result"]["success"]]
        ref = min(ipopt_ok, key=lambda d: d["fun"]) if ipopt_ok else None
        per_solver = {}
        for solver in SOLVER_ORDER:
            res = [r["result"] for r in mine if r["case"]["solver"] == solver]
            if not res:
                continue
            good = [d for d in res if d["success"]]
            funs = sorted(d["fun"] for d in good)
            best = min(good, key=lambda d: d["fun"]) if good else None
            dists = [_dist(d["lengths_mm"], ref["lengths_mm"]) for d in good] if ref else []
            row = {
                "objective": objective, "solver": solver, "unit": UNITS[objective],
                "cases": len(res), "verified": len(good),
                "best": funs[0] if funs else math.nan,
                "median": statistics.median(funs) if funs else math.nan,
                "max_violation": max(_finite(d["max_violation"]) for d in res),
                "median_wall_time_s": statistics.median(d["wall_time_s"] for d in res),
                "total_wall_time_s": sum(d["wall_time_s"] for d in res),
                "median_nfev": statistics.median(d["nfev"] for d in res),
                "median_distance_mm": statistics.median(dists) if dists else math.nan,
                "max_distance_mm": max(dists) if dists else math.nan,
                "best_lengths_mm": best["lengths_mm"] if best else None,
                "best_to_paper_design_mm": _dist(best["lengths_mm"], PAPER_LENGTHS_MM) if best else math.nan,
                "designs_mm": [d["lengths_mm"] for d in res],
            }
            per_solver[solver] = row
            rows.append(row)
        findings += _findings(objective, per_solver, config)
        ip, de_row = per_solver.get(SOLVER_IPOPT), per_solver.get(SOLVER_DE)
        if ip and de_row:
            headline[objective] = {
                "ipopt_best": ip["best"], "de_best": de_row["best"],
                "ipopt_median_wall_time_s": ip["median_wall_time_s"],
                "de_median_wall_time_s": de_row["median_wall_time_s"],
                "wall_time_ratio_de_over_ipopt": de_row["median_wall_time_s"] / ip["median_wall_time_s"],
                "wall_time_ratio_de_over_one_ipopt_start":
                    de_row["median_wall_time_s"] / (ip["median_wall_time_s"] / config.ipopt_starts),
                "ipopt_verified": f"{ip['verified']}/{ip['cases']}",
                "de_verified": f"{de_row['verified']}/{de_row['cases']}",
            }
    return {"rows": rows, "findings": findings, "headline": headline,
            "scale": _scale_note(config), "errors": [r["name"] for r in records if r["status"] != "ok"]}


def _scale_note(config: CompareConfig) -> str:
    if config.ground_mm is None:
        return ("ground link free: paper, transmission and torque are scale-invariant, so their "
                "designs are compared by objective, and distances between designs mean little")
    return (f"ground link fixed at {config.ground_mm:g} mm (the paper's) for every objective and solver, "
            "so the scale-invariant objectives (paper, transmission, torque) have isolated optima "
            "and distances between designs are meaningful")


def _findings(objective: str, rows: dict, config: CompareConfig) -> list[str]:
    out = []
    ip, de_row, band = rows.get(SOLVER_IPOPT), rows.get(SOLVER_DE), rows.get(SOLVER_BAND)
    unit = UNITS[objective]
    for solver, row in rows.items():
        if row["verified"] < row["cases"]:
            out.append(f"{objective}: {solver} returned {row['cases'] - row['verified']} of {row['cases']} "
                       f"designs that are not verified feasible (max violation {row['max_violation']:.3g})")
    if not (ip and de_row) or not (ip["verified"] and de_row["verified"]):
        return out
    f_ip, f_de = ip["best"], de_row["best"]
    scale = max(abs(f_ip), 1e-12)
    rel = (f_de - f_ip) / scale
    dist = _dist(de_row["best_lengths_mm"], ip["best_lengths_mm"])
    if rel < -BETTER_RTOL:
        what = (f"FINDING {objective}: DE finds a better point than IPOPT: {f_de:.6g} against {f_ip:.6g} {unit} "
                f"({rel:+.2e} relative), {dist:.3g} mm apart")
        if band and band["verified"]:
            f_band = band["best"]
            if f_de >= f_band - BETTER_RTOL * scale:
                what += (f"; IPOPT allowed DE's range band reaches {f_band:.6g} {unit}: the gain is what the "
                         "band buys, not a point IPOPT missed")
            else:
                what += (f"; even IPOPT allowed DE's range band reaches only {f_band:.6g} {unit}: DE found "
                         "a better basin than IPOPT's starts")
        out.append(what)
    elif rel > BETTER_RTOL:
        out.append(f"{objective}: IPOPT is better than DE: {f_ip:.6g} against {f_de:.6g} {unit} "
                   f"({rel:+.2e} relative), {dist:.3g} mm apart")
    else:
        out.append(f"{objective}: IPOPT and DE reach the same objective {f_ip:.6g} {unit} "
                   f"(relative difference {rel:+.1e}), {dist:.3g} mm apart")
    if abs(rel) <= AGREE_RTOL:
        out.append(f"{objective}: DE and IPOPT agree within {AGREE_RTOL:g} relative")
    ratio = de_row["median_wall_time_s"] / ip["median_wall_time_s"]
    out.append(f"{objective}: median wall time DE {de_row['median_wall_time_s']:.3g} s, IPOPT "
               f"{ip['median_wall_time_s']:.3g} s ({config.ipopt_starts} starts): DE/IPOPT = {ratio:.3g}, "
               f"DE / one IPOPT start = {ratio * config.ipopt_starts:.3g}")
    for solver in PAPER_SOLVERS:
        row = rows.get(solver)
        if row:
            designs = np.array(row["designs_mm"], dtype=float)
            close = [d for d in designs if _dist(d, PAPER_LENGTHS_MM) <= 1.0]
            out.append(f"{objective}: {solver} recovers the paper's 280/104/235/164 mm in {len(close)} of "
                       f"{len(designs)} seeds; its designs are "
                       + "; ".join(sorted({"/".join(f"{v:.0f}" for v in d) for d in designs})) + " mm")
    return out


def paper_reading_rows(records: Sequence[dict], config: CompareConfig) -> list[dict]:
    """The paper's DE, per reading: each distinct design it found (lengths rounded to 0.1 mm)
    with its seeds, pseudo-objective and terms, and whether it meets our constraints; first
    the paper's own design under both readings. Deterministic (no I/O)."""
    from formulation.cycle import crank_grid
    from solvers.de import PAPER_READINGS, paper_terms
    from solvers.verify import verify

    problem = config.problem("paper")
    theta2 = crank_grid(config.points)
    paper = np.array(PAPER_LENGTHS_MM)
    check = verify(paper, problem)
    rows = []
    for reading in PAPER_READINGS:
        t = {k: float(v[0]) for k, v in paper_terms(paper[:, None], reading, theta2, problem).items()}
        rows.append({"reading": reading, "design": "280/104/235/164 (paper)", "seeds": "",
                     "F": t["F"], "FO": t["FO"], "range": t["rocker_swing_deg"],
                     "gamma": f"{t['gamma_min_deg']:.1f}–{t['gamma_max_deg']:.1f}", "grashof": check.grashof,
                     "ours": "yes" if check.feasible else f"no: {check.worst_group}", "to_paper": 0.0})
    for solver in PAPER_SOLVERS:
        recs = [r for r in records if r["status"] == "ok" and r["case"]["objective"] == "paper"
                and r["case"]["solver"] == solver]
        groups: dict = {}
        for r in recs:
            key = tuple(round(v, 1) for v in r["result"]["lengths_mm"])
            groups.setdefault(key, []).append(r)
        for key, rs in sorted(groups.items(), key=lambda kv: kv[1][0]["result"]["extra"]["pseudo_objective"]):
            d = rs[0]["result"]
            t = d["extra"]["terms"]
            rows.append({"reading": solver.rsplit("-", 1)[1], "design": "/".join(f"{v:.1f}" for v in key),
                         "seeds": f"{len(rs)}/{len(recs)}", "F": d["extra"]["pseudo_objective"], "FO": t["FO"],
                         "range": t["rocker_swing_deg"],
                         "gamma": f"{t['gamma_min_deg']:.1f}–{t['gamma_max_deg']:.1f}",
                         "grashof": d["extra"]["grashof"],
                         "ours": "yes" if d["success"] else f"no: {d['extra']['worst_group']}",
                         "to_paper": _dist(d["lengths_mm"], PAPER_LENGTHS_MM)})
    return rows


PAPER_TABLE_COLUMNS = [("reading", "Reading"), ("design", "Design r1/r2/r3/r4 (mm)"), ("seeds", "Seeds"),
                       ("F", "Eq 31"), ("FO", "FO (°)"), ("range", "Swing (°)"), ("gamma", "γ (°)"),
                       ("grashof", "Linkage"), ("ours", "Meets ours"), ("to_paper", "To paper (mm)")]
PAPER_TABLE_FORMATS = {"F": ".5g", "FO": ".3f", "range": ".3f", "to_paper": ".1f"}


def paper_table_caption(config: CompareConfig) -> str:
    ground = (f"ground fixed at {config.ground_mm:g} mm" if config.ground_mm is not None else "ground free")
    return ("The paper's DE (population 50, 100–300 mm, " + ground + f", {config.points} crank angles) on its "
            "pseudo-objective eq 31 as printed and in the intended reading (solvers/de.py): the distinct "
            "designs found over the seeds, the pseudo-objective and its FO = |min θ4| (interior angle), the "
            "rocker swing, the transmission-angle range, and whether the design meets our constraints "
            "(fine grid). First rows: the paper's own design under both readings.")


CSV_COLUMNS = ("objective", "solver", "seed", "status", "success", "converged", "fun", "max_violation",
               "wall_time_s", "nfev", "nit", "r1_mm", "r2_mm", "r3_mm", "r4_mm", "rocker_range_deg",
               "distance_to_ipopt_best_mm", "distance_to_paper_design_mm", "message")


def csv_text(records: Sequence[dict], summary: dict) -> str:
    """One row per case. Pure."""
    best = {r["objective"]: r["best_lengths_mm"] for r in summary["rows"] if r["solver"] == SOLVER_IPOPT}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for rec in records:
        c, d = rec["case"], rec["result"] or {}
        x = d.get("lengths_mm") or [math.nan] * 4
        ref = best.get(c["objective"])
        w.writerow([c["objective"], c["solver"], c["seed"], rec["status"], d.get("success"), d.get("converged"),
                    d.get("fun"), d.get("max_violation"), d.get("wall_time_s"), d.get("nfev"), d.get("nit"),
                    *x, d.get("rocker_range_deg"), _dist(x, ref) if ref else None,
                    _dist(x, PAPER_LENGTHS_MM), d.get("message") or rec.get("error")])
    return buf.getvalue()


TABLE_COLUMNS = [("objective", "Objective"), ("solver", "Solver"), ("verified_text", "Verified"),
                 ("best", "Best"), ("median", "Median"), ("max_violation", "Max viol."),
                 ("median_wall_time_s", "Time (s)"), ("median_nfev", "f-evals"),
                 ("median_distance_mm", "Dist. (mm)"), ("best_to_paper_design_mm", "To paper (mm)")]


def table_rows(summary: dict) -> list[dict]:
    return [{**r, "objective": f"{r['objective']} ({r['unit']})", "verified_text": f"{r['verified']}/{r['cases']}"}
            for r in summary["rows"]]


def table_caption(config: CompareConfig) -> str:
    return (f"IPOPT (best of {config.ipopt_starts} generated starts) against differential evolution over "
            f"{len(config.seeds)} seeds, {config.points} crank angles; every design verified on the 0.01° grid. "
            f"Best/median over the verified designs; time and f-evals are medians per seed; Dist.: median "
            f"distance of the verified designs to IPOPT's best; To paper: best design to 280/104/235/164 mm. "
            f"Scale: {_scale_note(config)}.")


TABLE_NOTES = (
    "ipopt-band: IPOPT allowed DE's rocker-range band (|range − target| ≤ 5e-5 · target), the reference "
    "for a DE gain that the band buys.",
    "f-evals: IPOPT's objective evaluations summed over its starts; DE's individuals evaluated "
    "(scipy's own nfev counts vectorised calls).",
    "de-paper-*: the paper's pseudo-objective (eqs 24–31) as printed / intended; verified against our "
    "constraints, so Verified counts designs that also meet them.",
)


def _objective_time_figure(records, config, stem, dpi=150):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    from .figures import save_figure

    objs = list(config.objectives)
    fig = Figure(figsize=(3.2 * len(objs), 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(1, len(objs), squeeze=False)).ravel()
    markers = {SOLVER_IPOPT: "o", SOLVER_EXCHANGE: "D", SOLVER_BAND: "s", SOLVER_DE: "^", "de-paper-printed": "X",
               "de-paper-intended": "P"}
    for ax, objective in zip(axes, objs):
        mine = [r for r in records if r["status"] == "ok" and r["case"]["objective"] == objective
                and r["result"]["fun"] is not None]
        ref = [r["result"]["fun"] for r in mine if r["case"]["solver"] == SOLVER_IPOPT and r["result"]["success"]]
        f_ref = min(ref) if ref else 1.0
        for k, solver in enumerate(SOLVER_ORDER):
            pts = [(r["result"]["wall_time_s"], r["result"]["fun"], r["result"]["success"])
                   for r in mine if r["case"]["solver"] == solver]
            if not pts:
                continue
            t, f, s = (np.array(v, dtype=float) for v in zip(*pts))
            rel = (f - f_ref) / abs(f_ref)
            colour = f"C{k}"
            if np.any(s > 0):
                ax.scatter(t[s > 0], rel[s > 0], marker=markers[solver], color=colour, label=solver, s=22)
            if np.any(s == 0):
                ax.scatter(t[s == 0], rel[s == 0], marker=markers[solver], s=22, facecolors="none",
                           edgecolors=colour, label=f"{solver} (not verified)")
        ax.set_xscale("log")
        # only the decades are labelled: the minor ticks' labels (2x10^-2, 3x10^-2, ...)
        # ran into each other over a span of less than one decade
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_yscale("symlog", linthresh=1e-7)
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.margins(y=0.12)
        ax.set_xlabel("wall time per seed (s)")
        ax.set_ylabel("(objective − IPOPT best) / |IPOPT best|" if ax is axes[0] else "")
        ax.set_title(f"{objective} (IPOPT best {f_ref:.6g} {UNITS[objective]})", fontsize=8)
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=6)
    return save_figure(fig, stem, dpi)


SAME_DESIGN_MM = 1.0  # DE's best within this of IPOPT's shares IPOPT's panel in the figure


def design_panels(summary: dict) -> dict:
    """Label -> lengths for the designs figure: the paper's design, then for each objective
    IPOPT's best verified design, titled with DE's distance from it, and DE's own panel only
    when DE's best is more than :data:`SAME_DESIGN_MM` away (or IPOPT has none)."""
    out = {"paper's design": list(PAPER_LENGTHS_MM)}
    rows = {(r["objective"], r["solver"]): r for r in summary["rows"]}
    for objective in dict.fromkeys(r["objective"] for r in summary["rows"]):
        ip, dr = rows.get((objective, SOLVER_IPOPT)), rows.get((objective, SOLVER_DE))
        ip_x = ip["best_lengths_mm"] if ip else None
        de_x = dr["best_lengths_mm"] if dr else None
        if ip_x and de_x and _dist(ip_x, de_x) <= SAME_DESIGN_MM:
            out[f"{objective}: IPOPT (DE within {_dist(ip_x, de_x):.2g} mm)"] = ip_x
            continue
        if ip_x:
            out[f"{objective}: IPOPT"] = ip_x
        if de_x:
            out[f"{objective}: DE"] = de_x
    return out


def write_outputs(records, config: CompareConfig, out_dir, dpi: int = 150) -> dict:
    """CSV, summary.json, the LaTeX table and the figures; returns the summary."""
    from . import figures, latex

    out_dir = Path(out_dir)
    summary = aggregate(records, config)
    write_text(out_dir / "cases.csv", csv_text(records, summary))
    latex.write_table(table_rows(summary), TABLE_COLUMNS, out_dir / "nlp_vs_de.tex", table_caption(config),
                      "tab:nlp_vs_de", TABLE_FORMATS, notes=TABLE_NOTES)
    files = ["cases.csv", "nlp_vs_de.tex"]
    if config.paper_readings and "paper" in config.objectives:
        latex.write_table(paper_reading_rows(records, config), PAPER_TABLE_COLUMNS, out_dir / "paper_de.tex",
                          paper_table_caption(config), "tab:paper_de", PAPER_TABLE_FORMATS)
        files.append("paper_de.tex")
    figures.plot_designs(design_panels(summary), out_dir / "designs", dpi=dpi)
    _objective_time_figure(records, config, out_dir / "objective_vs_time", dpi)
    summary = {"tool": "ankle-design compare", **summary, "config": dataclasses.asdict(config),
               "versions": versions(),
               "files": [*files, "designs.png", "designs.pdf", "objective_vs_time.png",
                         "objective_vs_time.pdf", "summary.json"]}
    write_text(out_dir / "summary.json", json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n")
    return summary


TABLE_FORMATS = {"best": ".6g", "median": ".6g", "max_violation": ".1e", "median_wall_time_s": ".3g",
                 "median_nfev": ".0f", "median_distance_mm": ".3g", "best_to_paper_design_mm": ".1f"}


# --- the reproduce section --------------------------------------------------------------------------

def reproduce_study(rconfig, out_dir) -> tuple[str, CompareConfig, Path]:
    """The study ``ankle-design reproduce``'s "nlp_vs_de" runs: (module, its config, its
    directory), the reproduce grid and seeds (fewer with --quick)."""
    quick = rconfig.quick
    config = CompareConfig(seeds=tuple(rconfig.active_seeds), points=rconfig.grid_points,
                           ipopt_starts=2 if quick else 4, de_maxiter=1000 if quick else 3000,
                           de_tol=1e-6 if quick else 1e-8, de_popsize=10 if quick else 15,
                           design=rconfig.design, jobs=1 if quick else 2)
    return __name__, config, Path(out_dir) / "data" / "nlp_vs_de"


def reproduce_section(ctx) -> None:
    """``ankle-design reproduce``'s "nlp_vs_de": the study at the reproduce grid and seeds
    (fewer with --quick), records under data/nlp_vs_de/, tables/nlp_vs_de.tex, figures/designs."""
    from . import figures

    config, data_dir = reproduce_study(ctx.config, ctx.out_dir)[1:]
    data_dir.mkdir(parents=True, exist_ok=True)
    outcome = ctx.prefetched(__name__) or run_study(config, data_dir)
    records = outcome.records
    summary = aggregate(records, config)
    ctx.paragraph(f"{_scale_note(config).capitalize()}. Findings:")
    ctx.bullets(f + "." for f in summary["findings"])
    ctx.table("nlp_vs_de", table_rows(summary), TABLE_COLUMNS, table_caption(config), TABLE_FORMATS,
              notes=TABLE_NOTES)
    if config.paper_readings:
        ctx.table("paper_de", paper_reading_rows(records, config), PAPER_TABLE_COLUMNS,
                  paper_table_caption(config), PAPER_TABLE_FORMATS)
    panels = design_panels(summary)
    ctx.figure("designs", "The paper's design and, for each objective, the best verified design of IPOPT "
               f"(and of DE, drawn apart only when it is more than {SAME_DESIGN_MM:g} mm away), each at its two "
               f"dead centres ({_scale_note(config)}).",
               lambda stem: figures.plot_designs(panels, stem, dpi=ctx.dpi), width=1.0)
    ctx.figure("nlp_vs_de_time", "Objective against wall time per seed, each solver and objective "
               "(hollow: not verified feasible).",
               lambda stem: _objective_time_figure(records, config, stem, ctx.dpi), width=1.0)
    csv_path = data_dir / "cases.csv"
    write_text(csv_path, csv_text(records, summary))
    ctx.file(csv_path, "one row per (objective, solver, seed) case of the NLP-versus-DE study (CSV)")
    ctx.summary.update({"headline": summary["headline"], "findings": summary["findings"],
                        "scale": summary["scale"], "errors": summary["errors"],
                        "seeds": list(config.seeds), "points": config.points,
                        "cases_run": outcome.ran, "cases_reused": outcome.reused})


# --- command line -----------------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    # Defaults are None so that a --config file is only overridden by options actually
    # given; the help shows the built-in defaults.
    d = CompareConfig()
    arg = parser.add_argument
    arg("--config", metavar="FILE", default=None,
        help="TOML file: CompareConfig's keys at the top level (seeds = [0, 1, 2], points = 720, "
        "ground_mm = 280.0, ...) and a [design] table (e.g. [design.load] force_n = 100, N); "
        "options given here override it (default: none)")
    arg("--seeds", type=int, default=None, metavar="K",
        help=f"seeds 0..K-1 for DE and the IPOPT start generator, K in 1..{MAX_SEEDS} "
        f"(default: {len(d.seeds)})")
    arg("--out", metavar="DIR", default="results/compare",
        help="output directory, created after every other input is checked; records in "
        "DIR/records/ (default: %(default)s)")
    arg("--objectives", nargs="+", choices=OBJECTIVES, default=None,
        help="objectives to compare (default: all)")
    arg("--ground-mm", default=None, metavar="MM|free",
        help=f"fixed ground link, mm, in 100..300 (the length box), or 'free' (default: {d.ground_mm}, the paper's)")
    arg("--points", type=int, default=None,
        help=f"crank-grid points, 8..{MAX_POINTS} (the NLP grid) (default: {d.points})")
    arg("--starts", type=int, default=None,
        help=f"IPOPT: generated starts per seed, 1..{MAX_STARTS} (default: {d.ipopt_starts})")
    arg("--de-maxiter", type=int, default=None,
        help=f"DE generations, 1..{MAX_DE_MAXITER} (default: {d.de_maxiter})")
    arg("--de-tol", type=finite_float, default=None,
        help=f"DE relative tolerance, in [0, 1] (default: {d.de_tol:g})")
    arg("--no-paper-readings", action="store_true",
        help="leave out the paper's DE (printed and intended pseudo-objective)")
    engine.add_executor_arguments(parser)
    arg("--no-progress", action="store_true", help="no progress bar on stderr")


def config_from_args(args) -> CompareConfig:
    """CompareConfig from the --config file (its keys at the top level, the device in a
    [design] table), then the options given."""
    from .config import load_config

    base = load_config(CompareConfig, getattr(args, "config", None))
    given = {}
    for opt, lo, hi in (("seeds", 1, MAX_SEEDS), ("points", 8, MAX_POINTS), ("starts", 1, MAX_STARTS),
                        ("de_maxiter", 1, MAX_DE_MAXITER)):
        if getattr(args, opt) is not None:
            check_count(f"--{opt.replace('_', '-')}", getattr(args, opt), lo, hi)
    if args.de_tol is not None:
        check_range("--de-tol", args.de_tol, 0.0, 1.0, "(relative)")
    if args.seeds is not None:
        given["seeds"] = tuple(range(args.seeds))
    if args.objectives is not None:
        given["objectives"] = tuple(args.objectives)
    if args.ground_mm is not None:
        text = str(args.ground_mm).strip().lower()
        try:
            given["ground_mm"] = None if text == "free" else finite_float(text)
        except (ValueError, argparse.ArgumentTypeError):
            raise ValueError(f"--ground-mm = {args.ground_mm!r}: expected a finite length in mm or 'free'") from None
    for opt, name in (("points", "points"), ("starts", "ipopt_starts"), ("de_maxiter", "de_maxiter"),
                      ("de_tol", "de_tol"), ("jobs", "jobs"), ("scheduler", "scheduler")):
        if getattr(args, opt) is not None:
            given[name] = getattr(args, opt)
    if args.no_paper_readings:
        given["paper_readings"] = False
    return dataclasses.replace(base, **given)


def prepare(args):
    """Every check of the input, then the output directory: (config, out)."""
    config = config_from_args(args)
    engine.check_scheduler(args)
    return config, prepare_out_dir(args.out, "--out")  # after every other check: bad input writes nothing


def execute(args, prepared) -> int:
    """Run the study (resuming), write the outputs, print the findings."""
    config, out = prepared
    t0 = time.perf_counter()
    outcome = run_study(config, out, progress=not args.no_progress)
    summary = write_outputs(outcome.records, config, out)
    print(f"compare: {len(outcome.records)} cases ({outcome.ran} run, {outcome.reused} reused) on "
          f"{config.executor.describe()} in {time.perf_counter() - t0:.1f} s -> {out}/")
    print(f"  scale: {summary['scale']}")
    for f in summary["findings"]:
        print(f"  - {f}")
    print(f"  table {out / 'nlp_vs_de.tex'}, CSV {out / 'cases.csv'}, figures {out / 'designs.pdf'}, "
          f"{out / 'objective_vs_time.pdf'}, summary {out / 'summary.json'}")
    if summary["errors"]:
        print(f"  cases that raised: {', '.join(summary['errors'])}")
    return engine.report_errors("compare", summary["errors"], out)


def main(argv=None) -> int:
    from .cli import main as cli_main

    return cli_main(["compare", *(argv if argv is not None else sys.argv[1:])])


if __name__ == "__main__":
    sys.exit(main())
