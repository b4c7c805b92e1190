"""The paper's own method (section 4, eqs 24-33): differential evolution
(``scipy.optimize.differential_evolution``) on its pseudo-objectives, as printed and in the
intended reading (:mod:`formulation.paper_model` holds the equations and what each reading
means).

The link stage (:func:`solve_paper_de`, eqs 24-31)
==================================================

Section 4: "a population of 50 individuals and link lengths varying from 100 to 300 mm".
scipy's ``popsize`` multiplies the number of variables (4), so 50 cannot be asked for that
way; the population is an explicit ``init`` array of 50 Latin-hypercube points (seeded),
which scipy takes as the whole population (``result.population.shape == (50, 4)``,
:data:`PAPER_POPULATION`). Strategy, mutation and recombination are not given in the paper:
scipy's defaults (best1bin, dithered F in [0.5, 1), CR = 0.7). No gradient polish. The
pseudo-objective is evaluated on the crank grid of ``config.points`` angles.

What the readings find (``ankle-design compare`` / BENCHMARKS.md / docs/NLP_VS_DE.md): neither
recovers 280/104/235/164 mm. FO alone is minimised by a linkage whose rocker folds onto the
ground line, a singular (change-point or non-Grashof) linkage with FO = 0: the printed
reading goes there (h2 and h3 even reward it). The intended reading finds crank-rockers
with FO ~ 7.1 deg (pseudo-objective ~ 7.5 against 16.35 at the paper's design), all
similar (the pseudo-objective is scale-invariant, so the seeds differ in scale), which
violate the true transmission limits slightly because the penalties are soft: verified
against our constraints they are honestly ``success: false``.

The paper's second stage, the tube (eqs 27-28, 32-33), is not solved by DE here: as printed
its penalty terms do not depend on the cross-section, so F_t = the largest stress + a constant
and, with no mass term, a DE runs to the largest tube the bounds allow (a DE of that stage
measured it up to 9da4fb9; it had no caller and was removed; docs/NLP_VS_DE.md). The tube is
sized for least mass under the stress limit by :mod:`solvers.tube_sizing`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import differential_evolution
from scipy.stats import qmc

from formulation.cycle import crank_grid
from formulation.design import Design
from formulation.paper_model import PAPER_READINGS, PAPER_WEIGHTS, PaperReading, paper_terms
from formulation.problem import ProblemConfig
from ..result import DesignResult
from ..verify import verify
from .common import Counted, active_rows, columns, constraint_table, for_scipy, length_bounds

PAPER_POPULATION = 50  # section 4


@dataclass(frozen=True, eq=False)
class PaperPseudoObjective:
    """Eq 31 as scipy's objective (vectorised); pure and picklable."""

    reading: str
    theta2: np.ndarray
    config: ProblemConfig
    fo_convention: str = "interior"
    weights: tuple | None = None

    def __call__(self, x):
        cols, one = columns(x)
        f = paper_terms(cols, self.reading, self.theta2, self.config, self.fo_convention, self.weights)["F"]
        return for_scipy(f, one)


def paper_population(seed: int, bounds, n: int = PAPER_POPULATION) -> np.ndarray:
    """``n`` Latin-hypercube points in ``bounds`` (equal bounds stay fixed), shape (n, d)."""
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    pts = qmc.LatinHypercube(d=len(bounds), seed=seed).random(n)
    return lo + pts * (hi - lo)


def solve_paper_de(reading: PaperReading, config: ProblemConfig | None = None, design: Design | None = None,
                   seed: int = 0, *, maxiter: int = 3000, tol: float = 1e-8, atol: float = 0.0,
                   workers: int = 1, population: int = PAPER_POPULATION, fo_convention: str = "interior",
                   weights=None) -> DesignResult:
    """The paper's DE on its pseudo-objective (eqs 24-31) in the named reading, verified
    against ``config``'s true constraints (so a design that violates them is
    ``success: false`` with its violation). ``fun`` is our objective ``config.objective`` on
    the fine grid; the pseudo-objective and its terms are in ``extra``.

    Parameters
    ----------
    reading : "printed" or "intended" (:mod:`formulation.paper_model`).
    config : ProblemConfig, the bounds (default 100-300 mm), grid, target and limits.
    seed : int, seeds the Latin-hypercube population and scipy's generator.
    maxiter, tol, atol : scipy's; no gradient polish (the paper has none).
    population : int, the population size (the paper's 50).
    """
    if reading not in PAPER_READINGS:
        raise ValueError(f"reading = {reading!r}: expected one of {PAPER_READINGS}")
    config = config or ProblemConfig(objective="paper")
    design = design or Design()
    theta2 = crank_grid(config.points)
    fn = PaperPseudoObjective(reading, theta2, config, fo_convention,
                              None if weights is None else tuple(weights))
    bounds = length_bounds(config)
    init = paper_population(seed, bounds, population)
    vectorized = workers == 1
    counted = Counted(fn) if vectorized else fn
    t0 = time.perf_counter()
    res = differential_evolution(counted, bounds, init=init, seed=seed, maxiter=maxiter, tol=tol,
                                 atol=atol, polish=False, vectorized=vectorized, workers=workers,
                                 updating="deferred")
    wall = time.perf_counter() - t0
    pop = int(res.population.shape[0])
    nfev = counted.individuals if vectorized else int(res.nfev)
    x = np.asarray(res.x, dtype=float)
    check = verify(x, config, design)
    terms = {k: float(v[0]) for k, v in paper_terms(x[:, None], reading, theta2, config, fo_convention,
                                                     fn.weights).items()}
    converged = bool(res.success)
    success = converged and check.feasible
    message = f"{res.message}; pseudo-objective (eq 31, {reading}) = {terms['F']:.6g}"
    if not check.feasible:
        message += (f"; against our constraints: {check.grashof}, {check.worst_group} violated by "
                    f"{check.max_violation:.3g} > {check.tolerance:g}")
    constraints = constraint_table(x, config, design) if check.grashof == "crank-rocker" else {}
    return DesignResult(
        solver=f"de-paper-{reading}", objective=config.objective, x=tuple(float(v) for v in x),
        fun=check.fun, success=success, converged=converged,
        status="converged" if converged else ("maxiter" if res.nit >= maxiter else "failed"),
        message=message, nit=int(res.nit), nfev=int(nfev), wall_time_s=wall, seed=seed,
        max_violation=check.max_violation, verify_tolerance=check.tolerance,
        rocker_range_deg=check.rocker_range_deg,
        transmission_angle_extremes_deg=check.transmission_angle_extremes_deg,
        constraints=constraints, active=active_rows(constraints) if constraints else (),
        extra={"reading": reading, "pseudo_objective": terms["F"], "terms": terms,
               "weights": list(fn.weights or PAPER_WEIGHTS[reading]), "fo_convention": fo_convention,
               "population": pop, "generations": int(res.nit), "scipy_nfev": int(res.nfev),
               "grashof": check.grashof, "worst_group": check.worst_group,
               "maxiter": maxiter, "tol": tol, "points": config.points,
               "scipy_message": str(res.message)})

