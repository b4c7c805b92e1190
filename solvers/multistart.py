"""Multi-start: the same built NLP re-solved from several generated starts."""
from __future__ import annotations

import math
from dataclasses import replace

from formulation.design import Design
from formulation.problem import ProblemConfig
from .result import DesignResult
from .starts import crank_rocker_starts


def solve_from_starts(solver, config: ProblemConfig, design: Design, n_starts: int, seed: int = 0):
    """One DesignResult per generated start (the NLP is not rebuilt)."""
    starts = crank_rocker_starts(n_starts, config, seed=seed)
    return [solver.solve(x0, config=config, design=design, seed=seed) for x0 in starts]


def best_of_starts(solver, config: ProblemConfig, design: Design, seed: int = 0,
                   n_starts: int = 8) -> DesignResult:
    """The best verified result over ``n_starts`` starts, or, when none is verified, the
    failure with the smallest violation (so its status and message reach the user)."""
    results = solve_from_starts(solver, config, design, n_starts, seed)
    ok = [r for r in results if r.success]
    if ok:
        best = min(ok, key=lambda r: r.fun)
    else:
        best = min(results, key=lambda r: r.max_violation if math.isfinite(r.max_violation) else math.inf)
    extra = dict(best.extra)
    extra["starts"] = len(results)
    extra["successful_starts"] = len(ok)
    wall = sum(r.wall_time_s for r in results)
    nfev = sum(r.nfev for r in results)
    return replace(best, extra=extra, wall_time_s=wall, nfev=nfev)
