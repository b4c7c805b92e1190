"""Differential evolution (``scipy.optimize.differential_evolution``) for the link lengths:
the paper's own method (section 4, eqs 24-33), as printed and in its intended reading, and
DE on *our* problem, the same named constraint groups and objectives as the NLP.

DE on our problem (:func:`solve_de`)
====================================

The constraint groups of :func:`formulation.problem.evaluate_rows` (rocker range, Grashof,
transmission angle, link stress, singularity margin, fixed ground) are evaluated by the
numpy path of the same model, vectorised over the population (one call per generation,
``vectorized=True``; with ``workers > 1`` the objective is mapped over processes instead).
They reach scipy as one :class:`~scipy.optimize.NonlinearConstraint` whose components are
the groups' worst violations (>= 0, named by :data:`DE_GROUPS`), bound above by 0.

Why scipy's ``constraints=`` and not a penalty: scipy ranks members by Lampinen's
feasibility rules (a feasible member beats an infeasible one; infeasible ones compete on
their violations, feasible ones on the objective) and declares convergence only when the
whole population is feasible and its objective values agree (``tol``, ``atol``). A static
penalty ``f + big * violation`` was tried first and fails in two ways: its energies carry
the ``big`` offset, so scipy's relative ``tol`` declares an *infeasible* population
converged after ~20 generations; and a NaN anywhere (a linkage that does not assemble)
slips through comparisons unless it is handled term by term. Here a NaN row counts as a
violation of :data:`NAN_VIOLATION` for its group, so a non-crank-rocker is always
infeasible and still ranked by its (finite) Grashof margins.

The rocker-range equality cannot be hit exactly by a population method. DE keeps
``|range - target| / target <= range_band`` (default :data:`RANGE_BAND` = half of
:data:`solvers.verify.VERIFY_TOLERANCE`, i.e. 0.004 deg at 80 deg), so a DE design passes the
same fine-grid check as IPOPT's without any help. The band is a relaxation the NLP does not
get: on an objective that the range constraint holds back, DE's optimum is better than
IPOPT's by what the band buys (measured at N = 360, ground 280 mm: 3e-5 to 8e-5 relative;
IPOPT allowed the same band reaches DE's value, ``ankle-design compare``). A tighter band
costs DE dearly (measured, same setting, 3 seeds per objective: band 1e-6 takes 4-6x the
generations, 1100-2900 against 210-540; band 1e-7 does not converge in 3000 generations and
stops 4-69 % above the optimum). ``polish=True`` adds a local SLSQP step on the same numpy
rows with the exact equality (our polish, not scipy's, which would use the band); the DE
point is kept when the polished one does not verify.

``success`` = scipy's own success (converged by ``tol`` within ``maxiter``; with
constraints that implies a feasible population) *and* the fine-grid check of
:func:`solvers.verify.verify` on the returned design. ``nfev`` counts individuals whose
whole-cycle model was evaluated (every member of every generation, plus the polish
evaluations): in vectorised mode scipy's own ``nfev`` counts *calls* (one per generation),
which is kept as ``extra["scipy_nfev"]``.

The paper's DE (:func:`solve_paper_de`)
=======================================

Section 4: "a population of 50 individuals and link lengths varying from 100 to 300 mm".
scipy's ``popsize`` multiplies the number of variables (4), so 50 cannot be asked for that
way; the population is an explicit ``init`` array of 50 Latin-hypercube points (seeded),
which scipy takes as the whole population (``result.population.shape == (50, 4)``,
:data:`PAPER_POPULATION`). Strategy, mutation and recombination are not given in the paper:
scipy's defaults (best1bin, dithered F in [0.5, 1), CR = 0.7). No gradient polish.

The pseudo-objective, eq 31: F = FO + sum_j w_j max(1e-10, c_j)^2 over c = (h1, h2, h3, g1),
evaluated on the crank grid of ``config.points`` angles (the paper's grid is not given).
Angles in degrees (the 80, 120, 30 deg normalisers say the code worked in degrees).
theta4 and gamma come from eqs 1-9 as printed (:func:`paper_cycle`); where the linkage
cannot assemble, the arccos arguments leave [-1, 1] and MATLAB's complex arccos has real
part arccos(clip(z)) (0 or pi), which is what we use for theta4 and gamma; the imaginary
part goes to h1. (MATLAB's max of a complex array orders by modulus; we order real parts.
It only matters where h1 > 0 already dominates.)

Each term, printed and intended:

* **h1 = |max(imag(gamma))|** (eq 24): gamma = acos(z), z = (r4^2 + r3^2 - s^2)/(2 r4 r3).
  The names ``imag``/``max``/``abs`` are MATLAB's, and MATLAB defines
  acos(z) = -i log(z + i sqrt(1 - z^2)): acos(2) = +1.317i, acos(-2) = pi - 1.317i. So the
  imaginary part is +acosh(z) where s < |r3 - r4| (z > 1) but -acosh(-z) where s > r3 + r4
  (z < -1). *Printed*: that signed imaginary part, max over the cycle, absolute value: a
  linkage that assembles at some angles and fails with z < -1 at others has
  max(imag) = 0, so h1 = 0 - the printed term misses half of the failures (and numpy's
  arccos(2 + 0j) = -1.317j has the opposite sign, so a Python port would miss the other
  half). *Intended*: max |imag| = acosh(max(1, max |z|)), both ways.
* **h2 = |max theta4 - min theta4| / 80 deg** (eq 25), an "equality constraint" driven to
  zero. *Printed*: that pushes the rocker range to zero (a rocker that does not move).
  *Intended*: |range - 80 deg| / 80 deg (``config.target_range_deg``).
* **h3 = |max gamma - min gamma| / 120 deg** (eq 26). *Printed*: pushes the swing of the
  transmission angle to zero. 120 deg is the width of the usual 30-150 deg band, and g1 is
  that band's lower side, so we read the *intended* h3 as its upper side:
  max(0, max gamma - 150 deg) / 120 deg (``config.transmission_max_deg``). (The other
  candidate, max(0, swing - 120 deg)/120 deg, does not keep max gamma below 150 deg.)
* **g1 = -min(gamma) / 30 deg** (eq 29). *Printed*: negative for every gamma > 0, so
  max(1e-10, g1) = 1e-10 and the term never acts. *Intended*: 1 - min gamma / 30 deg (<= 0
  when min gamma >= 30 deg, ``config.transmission_min_deg``).
* **FO = |min theta4|** (eq 30), degrees, in the paper's reporting convention: the interior
  angle between the rocker and O4O2 (docs/MODEL.md: the paper's 16.33 deg is 180 deg - theta4
  of eqs 8-9), the same angle as our ``paper`` objective. ``fo_convention="eq8_9"`` takes
  eqs 8-9 literally instead.
* **Weights** (eq 31): *printed*, 1000 on h1 only and 1 on the others; *intended*, 1000 on
  every term (the brackets of "1000 (h1^2 + h2^2 + h3^2 + g1^2)" read as lost). With unit
  weights a 1 deg range error costs (1/80)^2 = 1.6e-4 against an FO measured in degrees, so
  the printed weights cannot hold the range; the DE shows it.

What the readings find (``ankle-design compare`` / BENCHMARKS.md / README): neither
recovers 280/104/235/164 mm. FO alone is minimised by a linkage whose rocker folds onto the
ground line, a singular (change-point or non-Grashof) linkage with FO = 0: the printed
reading goes there (h2 and h3 even reward it). The intended reading finds crank-rockers
with FO ~ 7.1 deg (pseudo-objective ~ 7.5 against 16.35 at the paper's design), all
similar (the pseudo-objective is scale-invariant, so the seeds differ in scale), which
violate the true transmission limits slightly because the penalties are soft: verified
against our constraints they are honestly ``success: false``.

The section stage (:func:`solve_paper_section_de`, eqs 27-28, 32-33)
===================================================================

Variables: tube width, height and wall. FO = max over links of max |sigma_ri| (eq 32);
F_t adds h4 = max|2 R32y + 2 R43y + 2 R14y| and h5 (x components) to eq 31's terms
(eq 33). Every penalty term depends on the lengths and the load only, none on the section,
so F_t = FO + constant: the DE minimises the largest stress, and with no mass or cost term
it runs to the largest tube the bounds allow (it stops just short of the corner: the constant,
~2.6e5 for the paper's design, dwarfs FO, ~0.1 MPa, in scipy's relative convergence test). h4/h5 as printed are sums of pin-force
components of three different pins, which vanish for no linkage (with the two-force
solution R32 = R43 = f, R14 = f - F_E, the sum is 2 (3 f - F_E)); they could only have
meant a force-balance residual, which a solved equilibrium satisfies identically. The
*intended* section stage is least area (mass per length) subject to the stress limit
(penalised, weight 1000), with the beam reading of the stresses.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution, minimize
from scipy.stats import qmc

from formulation.cycle import crank_grid, point_model
from formulation.design import Design, TubeSection
from formulation.kinematics import dead_centre_rocker_angles, diagonal
from formulation.problem import (LENGTH_SCALE_M, PARAMETERS, ProblemConfig, design_rows, evaluate_rows,
                                 parameter_vector, per_angle_rows, violation)
from formulation.statics import pin_forces
from formulation.kinematics import smooth_form
from formulation.stress import beam_stresses, printed_stresses
from .result import DesignResult
from .verify import VERIFY_TOLERANCE, verify

PaperReading = Literal["printed", "intended"]
PAPER_READINGS: tuple[str, ...] = ("printed", "intended")
PAPER_POPULATION = 50  # section 4
PAPER_PENALTY_FLOOR = 1e-10  # the max(1e-10, .) of eq 31
PAPER_WEIGHTS = {"printed": (1000.0, 1.0, 1.0, 1.0), "intended": (1000.0, 1000.0, 1000.0, 1000.0)}
RANGE_BAND = 0.5 * VERIFY_TOLERANCE  # DE's tolerance band on the normalised range equality
NAN_VIOLATION = 10.0  # a group with a NaN row (linkage does not assemble) counts this much
ACTIVE_TOLERANCE = VERIFY_TOLERANCE  # a DE row this close to its bound is reported active
MODEL_KEYS = ("load_fx_n", "load_fy_n", "load_arm_m", "area_m2", "second_moment_m4", "fibre_m")

# The constraint groups DE sees, in this order (ground_length only when the scale is fixed).
PER_ANGLE_GROUPS = ("transmission_min", "transmission_max", "stress_ground", "stress_crank",
                    "stress_coupler", "stress_rocker", "singularity")
DE_GROUPS = ("rocker_range", "grashof", *PER_ANGLE_GROUPS)


# --- DE on our problem ----------------------------------------------------------------------------

def _columns(x) -> tuple[np.ndarray, bool]:
    """scipy passes (N,) or (N, S); always work on (4, S) metres-to-be."""
    x = np.asarray(x, dtype=float)
    return (x.reshape(x.shape[0], 1), True) if x.ndim == 1 else (x, False)


def _model(r, p, theta2):
    return point_model(*r, theta2, *(p[PARAMETERS.index(k)] for k in MODEL_KEYS))


def objective_columns(lengths_mm, p, objective: str, theta2) -> np.ndarray:
    """The objective of each column of ``lengths_mm`` (4, S) in its reporting unit, the
    vectorised twin of :func:`formulation.problem.objective_value` (tests check they agree)."""
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    if objective == "compact":
        return 1000.0 * r.sum(axis=0)
    if objective == "paper":
        return np.degrees(np.abs(np.pi - dead_centre_rocker_angles(*r)[1]))
    m = _model([ri[:, None] for ri in r], p, np.asarray(theta2)[None, :])
    if objective == "transmission":
        return np.degrees(np.max(np.abs(m["gamma"] - np.pi / 2), axis=1))
    if objective == "torque":
        return np.max(np.abs(m["torque"]), axis=1)
    raise ValueError(f"objective = {objective!r}: expected one of paper, transmission, torque, compact")


def group_violations(lengths_mm, p, config: ProblemConfig, theta2, range_band: float = 0.0) -> dict:
    """{group: worst violation (>= 0) of each column}, the same rows as
    :func:`formulation.problem.evaluate_rows` (the rocker range with a band of ``range_band``
    on its normalised value); NaN rows count :data:`NAN_VIOLATION`."""
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    theta2 = np.asarray(theta2, dtype=float)
    out = {}
    with np.errstate(all="ignore"):
        drows = design_rows(list(r), p, config.fixes_ground)
        rows = per_angle_rows([ri[:, None] for ri in r], p, theta2[None, :], "compact",
                              config.singularity_measure)

        def worst(values, axis):
            v = np.where(np.isnan(values), NAN_VIOLATION, values)
            return np.max(v, axis=axis)

        rng = np.asarray(drows["rocker_range"], dtype=float)
        out["rocker_range"] = np.where(np.isnan(rng), NAN_VIOLATION,
                                       np.maximum(np.abs(rng) - range_band, 0.0))
        out["grashof"] = worst(violation("grashof", np.asarray(drows["grashof"])), 0)
        for g in PER_ANGLE_GROUPS:
            out[g] = worst(violation(g, np.broadcast_to(rows[g], (r.shape[1], theta2.size))), 1)
        if config.fixes_ground:
            out["ground_length"] = worst(violation("ground_length", np.atleast_2d(drows["ground_length"])), 0)
    return out


# --- the fast evaluation of a population: one model per generation ----------------------------

def _extreme(a, reduce, nan_reduce, nan_when_infinite: bool = False):
    """Row-wise ``reduce`` of ``a`` (S, N) and the rows holding a NaN, whose value is then
    ``nan_reduce`` over the rest (NaN when nothing is left). ``nan_when_infinite``: an
    infinity counts as a NaN (for ``|f| / A``, which stands for ``|f| / A + (0 f) c / I``)."""
    value = reduce(a, axis=1)
    flag = ~np.isfinite(value) if nan_when_infinite else np.isnan(value)
    if flag.any():
        rest = a[flag]
        if nan_when_infinite:
            rest[~np.isfinite(rest)] = np.nan
        value[flag] = nan_reduce.reduce(rest, axis=1)
    return value, flag


def _population_extremes(r, p, theta2, measure: str) -> dict:
    """Per column of ``r`` (4, S, metres), the extreme over the crank grid of every
    per-angle quantity the DE constraint groups read, each *exactly* (bit for bit) what
    :func:`group_violations` reduces: {name: (extreme (S,), rows with a NaN)}. In a row with
    a NaN the extreme is over the other angles (the reference counts the NaN angles as
    :data:`NAN_VIOLATION`).

    The numpy twin of :func:`formulation.cycle.point_model` restricted to what DE reads: the
    same operations on the same operands in the same order, element by element (so the
    same floating-point values), with each sin and cos taken once (the reference takes
    cos(theta4) and sin(theta4) three times each, for the statics and the rocker's stress),
    without what no DE group reads (the crank torque, sin gamma unless it is the
    singularity measure), and reduced over the grid before the per-row transforms. Each
    transform of a group (``x / allowable - 1``, ``x - limit``, ``limit - x``, the
    eigenvalue ``(3 - sqrt(1 + 4 q)) / 2``, the violation) is monotone under IEEE rounding,
    so the worst of the transformed rows is the transform of the extreme, bit for bit.
    Ground and coupler: sigma = |f| / A + (0 f) c / I, which is |f| / A for a finite f and
    NaN for an infinite one. tests/test_de.py checks all of it against the reference on
    random populations and through seeded DE runs."""
    fx, fy, arm, area, second, fibre = (p[PARAMETERS.index(k)] for k in MODEL_KEYS)
    r1, r2, r3, r4 = (ri[:, None] for ri in r)
    t2 = np.asarray(theta2, dtype=float)[None, :]
    c2, s2 = np.cos(t2), np.sin(t2)
    # smooth_form (formulation.kinematics)
    ax, ay = r2 * c2, r2 * s2
    phi = np.pi - np.arctan2(ay, r1 - ax)
    s = np.sqrt((ax - r1) ** 2 + ay ** 2)
    ss = s ** 2
    r3s, r4s = r3 ** 2, r4 ** 2
    lam = np.arccos((r4s + ss - r3s) / (2 * r4 * s))
    psi = np.arccos((r3s + ss - r4s) / (2 * r3 * s))
    gamma = np.arccos((r3s + r4s - ss) / (2 * r3 * r4))
    theta3 = phi - np.pi + psi
    theta4 = phi - lam
    del ax, ay, phi, s, ss, lam, psi
    # pin_forces (formulation.statics)
    c3, s3, c4, s4 = np.cos(theta3), np.sin(theta3), np.cos(theta4), np.sin(theta4)
    tension = arm * (c4 * fy - s4 * fx) / (r4 * np.sin(theta3 - theta4))
    f43x, f43y = tension * c3, tension * s3
    del c3, s3
    # beam stresses (formulation.stress)
    crank = (np.abs(f43x * c2 + f43y * s2) / area
             + np.abs(-f43x * s2 + f43y * c2) * r2 * fibre / second)
    beyond = arm > r4
    far0, far1 = np.where(beyond, fx, -f43x), np.where(beyond, fy, -f43y)
    rocker = (np.maximum(np.abs((f43x - fx) * c4 + (f43y - fy) * s4), np.abs(far0 * c4 + far1 * s4)) / area
              + np.abs(-far0 * s4 + far1 * c4) * np.abs(r4 - arm) * fibre / second)
    del far0, far1, c4, s4
    out = {"gamma_min": _extreme(gamma, np.min, np.fmin), "gamma_max": _extreme(gamma, np.max, np.fmax),
           "stress_crank": _extreme(crank, np.max, np.fmax), "stress_rocker": _extreme(rocker, np.max, np.fmax)}
    del crank, rocker
    for key, force in (("stress_ground", f43x), ("stress_coupler", tension)):
        largest, flag = _extreme(np.abs(force), np.max, np.fmax, nan_when_infinite=True)
        out[key] = (largest / area, flag)
    del f43x, f43y
    # singularity (formulation.singularity)
    if measure == "eigenvalue":
        q, flag = _extreme(np.cos(theta3 - t2) ** 2 + np.cos(theta4 - theta3) ** 2, np.max, np.fmax)
        out["margin_min"] = ((3 - np.sqrt(1 + 4 * q)) / 2, flag)
    else:
        out["margin_min"] = _extreme(np.sin(theta4 - theta3), np.min, np.fmin)
    out["_torque_parts"] = (tension, r2, theta3, t2)  # for the torque objective of some columns
    return out


def fast_group_violations(lengths_mm, p, config: ProblemConfig, theta2, range_band: float = 0.0,
                          objective: str | None = None) -> tuple[dict, np.ndarray, np.ndarray]:
    """:func:`group_violations` (the same values, bit for bit) from one evaluation of the
    model per population (:func:`_population_extremes`), and, for ``objective``
    ``"transmission"`` or ``"torque"``, the objective of :func:`objective_columns` for the
    feasible columns (every group 0: the only ones scipy asks the objective of).

    Returns (violations, objective values (S,), mask of the columns whose value is given)."""
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    n = r.shape[1]
    out = {}
    with np.errstate(all="ignore"):
        drows = design_rows(list(r), p, config.fixes_ground)
        rng = np.asarray(drows["rocker_range"], dtype=float)
        out["rocker_range"] = np.where(np.isnan(rng), NAN_VIOLATION, np.maximum(np.abs(rng) - range_band, 0.0))
        g = violation("grashof", np.asarray(drows["grashof"]))
        out["grashof"] = np.max(np.where(np.isnan(g), NAN_VIOLATION, g), axis=0)
        e = _population_extremes(r, p, theta2, config.singularity_measure)
        allowable = _param(p, "allowable_stress_pa")
        rows = {"transmission_min": (e["gamma_min"][0] - _param(p, "gamma_min_rad"), e["gamma_min"][1]),
                "transmission_max": (_param(p, "gamma_max_rad") - e["gamma_max"][0], e["gamma_max"][1]),
                **{f"stress_{link}": (e[f"stress_{link}"][0] / allowable - 1.0, e[f"stress_{link}"][1])
                   for link in ("ground", "crank", "coupler", "rocker")},
                "singularity": (e["margin_min"][0] - _param(p, "singularity_min"), e["margin_min"][1])}
        for key, (worst_row, has_nan) in rows.items():
            v = violation(key, worst_row)
            out[key] = np.where(has_nan, np.fmax(NAN_VIOLATION, v), v)
        if config.fixes_ground:
            gl = violation("ground_length", np.atleast_2d(drows["ground_length"]))
            out["ground_length"] = np.max(np.where(np.isnan(gl), NAN_VIOLATION, gl), axis=0)
        values = np.full(n, np.nan)
        given = np.zeros(n, dtype=bool)
        if objective in ("transmission", "torque"):
            given = np.ones(n, dtype=bool)
            for v in out.values():
                given &= v == 0
            if objective == "transmission":
                values[given] = np.degrees(np.maximum(np.abs(e["gamma_max"][0][given] - np.pi / 2),
                                                      np.abs(e["gamma_min"][0][given] - np.pi / 2)))
            elif given.any():
                tension, r2, theta3, t2 = e["_torque_parts"]
                torque = -tension[given] * r2[given] * np.sin(theta3[given] - t2)
                values[given] = np.max(np.abs(torque), axis=1)
    return out, values, given


def _param(p, name):
    return p[PARAMETERS.index(name)]


class _PopulationObjective:
    """The objective values of the last population the constraints saw, by column: scipy
    asks for the constraints of a whole trial population and then for the objective of its
    feasible members, so the objective reads what the constraints' model evaluation found
    instead of evaluating the model again. Lives in one process (``workers == 1``)."""

    def __init__(self):
        self.values: dict[bytes, float] = {}

    @staticmethod
    def _keys(cols) -> list[bytes]:
        rows = np.ascontiguousarray(np.asarray(cols, dtype=float).T)
        return [row.tobytes() for row in rows]

    def store(self, cols, values, given) -> None:
        keys = self._keys(cols)
        self.values = {keys[j]: float(values[j]) for j in np.flatnonzero(given)}

    def lookup(self, cols) -> tuple[np.ndarray, np.ndarray]:
        keys = self._keys(cols)
        found = np.array([k in self.values for k in keys], dtype=bool)
        values = np.array([self.values.get(k, np.nan) for k in keys], dtype=float)
        return values, found


@dataclass(frozen=True, eq=False)
class DEConstraints:
    """The constraint function handed to scipy: (M, S) worst violations per group. Pure and
    picklable (``workers > 1``). ``fast`` (default) evaluates them by
    :func:`fast_group_violations` (the same values as :func:`group_violations`, the
    reference, which ``fast=False`` uses); with ``shared``, it also leaves the objective of
    the feasible columns there for :class:`DEObjective`."""

    config: ProblemConfig
    p: np.ndarray
    theta2: np.ndarray
    range_band: float
    fast: bool = True
    shared: _PopulationObjective | None = None

    @property
    def groups(self) -> tuple[str, ...]:
        return DE_GROUPS + (("ground_length",) if self.config.fixes_ground else ())

    def __call__(self, x):
        cols, one = _columns(x)
        if self.fast:
            objective = self.config.objective if self.shared is not None else None
            v, values, given = fast_group_violations(cols, self.p, self.config, self.theta2, self.range_band,
                                                     objective)
            if self.shared is not None:
                self.shared.store(cols, values, given)
        else:
            v = group_violations(cols, self.p, self.config, self.theta2, self.range_band)
        out = np.stack([v[g] for g in self.groups])
        return out[:, 0] if one else out


@dataclass(frozen=True, eq=False)
class DEObjective:
    """The objective handed to scipy (reporting unit), NaN -> a large finite value. Pure.
    With ``shared``, the columns the constraints have just evaluated are read from there
    (the same values), the others computed by :func:`objective_columns`."""

    objective: str
    p: np.ndarray
    theta2: np.ndarray
    shared: _PopulationObjective | None = None

    def __call__(self, x):
        cols, one = _columns(x)
        with np.errstate(all="ignore"):
            if self.shared is not None:
                f, found = self.shared.lookup(cols)
                if not found.all():
                    f[~found] = objective_columns(cols[:, ~found], self.p, self.objective, self.theta2)
            else:
                f = objective_columns(cols, self.p, self.objective, self.theta2)
        f = np.where(np.isfinite(f), f, 1e12)
        return float(f[0]) if one else f


class _Counted:
    """Counts the individuals passed through a (vectorised) function; host process only."""

    def __init__(self, fn):
        self.fn, self.individuals, self.calls = fn, 0, 0

    def __call__(self, x):
        x = np.asarray(x)
        self.calls += 1
        self.individuals += 1 if x.ndim == 1 else x.shape[1]
        return self.fn(x)


def _bounds(config: ProblemConfig) -> list[tuple[float, float]]:
    b = [(config.lower_mm, config.upper_mm)] * 4
    if config.fixes_ground:
        b[0] = (config.ground_mm, config.ground_mm)  # scipy keeps an equal-bounds variable fixed
    return b


def _constraint_table(lengths_mm, config, design):
    p = parameter_vector(config, design)
    with np.errstate(all="ignore"):
        rows = evaluate_rows(np.asarray(lengths_mm) / 1000.0, p, config)
    return {g: np.asarray(v, dtype=float).tolist() for g, v in rows.items()}


def _active(constraints: dict) -> tuple:
    from formulation.problem import ROW_BOUNDS

    names = []
    for g, values in constraints.items():
        lb, ub = ROW_BOUNDS[g]
        for k, v in enumerate(values):
            if math.isfinite(v) and min(abs(v - lb), abs(v - ub)) <= ACTIVE_TOLERANCE:
                names.append(g if len(values) == 1 and g in ("rocker_range", "ground_length") else f"{g}[{k}]")
    return tuple(names)


def solve_de(config: ProblemConfig, design: Design | None = None, seed: int = 0, *,
             maxiter: int = 3000, tol: float = 1e-8, atol: float = 0.0, popsize: int = 15,
             workers: int = 1, polish: bool = False, range_band: float = RANGE_BAND,
             strategy: str = "best1bin", mutation=(0.5, 1.0), recombination: float = 0.7,
             init: str = "sobol", fast: bool = True) -> DesignResult:
    """DE on our problem (``config.objective`` under every constraint group of the NLP).

    Parameters
    ----------
    config, design : the problem and the device data (load, section, material).
    seed : int, seeds scipy's generator (same seed, same result).
    maxiter, tol, atol, popsize, strategy, mutation, recombination, init :
        scipy's; ``init="sobol"`` rounds the population up to a power of two (64 for the
        default 15 x 4).
    workers : 1 evaluates the population in one vectorised call per generation; > 1 maps
        the objective over processes (scipy then evaluates the constraints serially).
    polish : bool, an SLSQP step on the same numpy rows with the exact range equality.
    range_band : float, DE's band on |range - target| / target.
    fast : bool, True (default): the constraints evaluate the model once per population
        (:func:`fast_group_violations`) and, with ``workers == 1``, leave the objective of
        the feasible members for the objective function; False: the straightforward
        reference path (:func:`group_violations`, :func:`objective_columns`, the model
        evaluated again for the objective). Both give the same values bit for bit, so the
        same result (tests/test_de.py); ``fast`` only saves time.

    Returns
    -------
    DesignResult with solver ``"de"``; never raises for a failed search.
    """
    design = design or Design()
    p = parameter_vector(config, design)
    theta2 = crank_grid(config.points)
    vectorized = workers == 1
    shared = _PopulationObjective() if fast and vectorized and config.objective in ("transmission", "torque") \
        else None
    cons_fn = DEConstraints(config, p, theta2, range_band, fast=fast, shared=shared)
    obj_fn = DEObjective(config.objective, p, theta2, shared=shared)
    cons = _Counted(cons_fn)  # scipy evaluates constraints in this process, also with workers
    obj = _Counted(obj_fn) if vectorized else obj_fn
    t0 = time.perf_counter()
    res = differential_evolution(
        obj, _bounds(config), constraints=NonlinearConstraint(cons, -np.inf, 0.0),
        seed=seed, maxiter=maxiter, tol=tol, atol=atol, popsize=popsize, strategy=strategy,
        mutation=mutation, recombination=recombination, init=init, polish=False,
        vectorized=vectorized, workers=workers, updating="deferred")
    wall = time.perf_counter() - t0
    population = int(res.population.shape[0])
    nfev = cons.individuals  # every individual's whole-cycle model, for the constraints
    obj_individuals = obj.individuals if vectorized else int(res.nfev)
    x_de = np.asarray(res.x, dtype=float)
    check = verify(x_de, config, design)
    extra = {
        "population": population, "generations": int(res.nit), "scipy_nfev": int(res.nfev),
        "objective_evaluations": int(obj_individuals), "range_band": range_band,
        "maxiter": maxiter, "tol": tol, "atol": atol, "popsize": popsize, "strategy": strategy,
        "init": init, "workers": workers, "vectorized": vectorized,
        "scipy_message": str(res.message), "de_grid_fun": float(res.fun),
        "de_grid_violation": dict(zip(cons_fn.groups, map(float, cons_fn(x_de)))),
        "worst_group": check.worst_group, "points": config.points,
    }
    x_final, polish_note = x_de, ""
    if polish:
        t1 = time.perf_counter()
        polished = polish_slsqp(x_de, config, design)
        wall += time.perf_counter() - t1
        nfev += polished["nfev"]
        extra["polish"] = {k: v for k, v in polished.items() if k != "x"}
        extra["de_x"] = x_de.tolist()
        extra["de_fun"] = check.fun
        extra["de_max_violation"] = check.max_violation
        pcheck = verify(polished["x"], config, design)
        extra["polish"]["verified"] = pcheck.feasible
        if pcheck.feasible:
            x_final, check = np.asarray(polished["x"]), pcheck
            polish_note = "; polished by SLSQP with the exact range equality"
        else:
            polish_note = (f"; SLSQP polish not kept ({polished['message']}; fine-grid "
                           f"violation {pcheck.max_violation:.3g})")
    converged = bool(res.success)
    success = converged and check.feasible
    message = str(res.message) + polish_note
    if converged and not check.feasible:
        message += (f"; but the fine-grid check failed: {check.worst_group} violated by "
                    f"{check.max_violation:.3g} > {check.tolerance:g}")
    constraints = _constraint_table(x_final, config, design)
    return DesignResult(
        solver="de", objective=config.objective, x=tuple(float(v) for v in x_final), fun=check.fun,
        success=success, converged=converged,
        status="converged" if converged else ("maxiter" if res.nit >= maxiter else "failed"),
        message=message, nit=int(res.nit), nfev=int(nfev), wall_time_s=wall, x0=None, seed=seed,
        max_violation=check.max_violation, verify_tolerance=check.tolerance,
        rocker_range_deg=check.rocker_range_deg,
        transmission_angle_extremes_deg=check.transmission_angle_extremes_deg,
        constraints=constraints, active=_active(constraints), extra=extra)


# --- the optional local polish: SLSQP on the same numpy rows, exact equality -------------------

def polish_slsqp(x0_mm, config: ProblemConfig, design: Design | None = None, maxiter: int = 200) -> dict:
    """SLSQP from ``x0_mm`` on the numpy rows of ``config`` (its grid), the rocker range as an
    exact equality, the min-max objectives through an epigraph variable as in the NLP.
    Returns {"x", "fun", "success", "message", "nit", "nfev"} (x in mm)."""
    design = design or Design()
    p = parameter_vector(config, design)
    theta2 = crank_grid(config.points)
    epi = config.objective in ("transmission", "torque")
    fixed = config.fixes_ground
    free = slice(1, 4) if fixed else slice(0, 4)
    scale = 1000.0 * LENGTH_SCALE_M  # mm per scaled unit
    counter = {"n": 0}

    def lengths(z):
        r = np.empty(4)
        if fixed:
            r[0] = config.ground_mm
        r[free] = z[: (3 if fixed else 4)] * scale
        return r

    def rows(z):
        counter["n"] += 1
        r = lengths(z)
        with np.errstate(all="ignore"):
            rr = evaluate_rows(r / 1000.0, p, config, theta2)
        ineq = [np.asarray(rr["grashof"])]
        for g in PER_ANGLE_GROUPS:
            v = np.asarray(rr[g])
            ineq.append(-v if g.startswith("stress") else v)
        if epi:
            m = _model(r / 1000.0, p, theta2)
            h = (m["gamma"] - np.pi / 2) if config.objective == "transmission" else \
                m["torque"] / p[PARAMETERS.index("torque_ref_nm")]
            t = z[-1]
            ineq += [t - h, t + h]
        out = np.nan_to_num(np.concatenate(ineq), nan=-NAN_VIOLATION)
        return out, float(np.nan_to_num(rr["rocker_range"][0], nan=NAN_VIOLATION))

    def f(z):
        if epi:
            return z[-1]
        r = lengths(z)
        if config.objective == "compact":
            return float(np.sum(r)) / scale
        folded = dead_centre_rocker_angles(*(r / 1000.0))[1]
        return float((np.pi - folded) ** 2)

    z0 = list(np.asarray(x0_mm, dtype=float)[free] / scale)
    if epi:
        r0 = np.asarray(x0_mm, dtype=float) / 1000.0
        m0 = _model(r0, p, theta2)
        h0 = (m0["gamma"] - np.pi / 2) if config.objective == "transmission" else \
            m0["torque"] / p[PARAMETERS.index("torque_ref_nm")]
        z0.append(float(np.nanmax(np.abs(h0))))
    lo, hi = config.lower_mm / scale, config.upper_mm / scale
    bounds = [(lo, hi)] * (3 if fixed else 4) + ([(0.0, None)] if epi else [])
    cons = [{"type": "ineq", "fun": lambda z: rows(z)[0]},
            {"type": "eq", "fun": lambda z: np.array([rows(z)[1]])}]
    with np.errstate(all="ignore"):
        sol = minimize(f, np.array(z0), method="SLSQP", bounds=bounds, constraints=cons,
                       options={"maxiter": maxiter, "ftol": 1e-12})
    return {"x": lengths(sol.x).tolist(), "fun": float(sol.fun), "success": bool(sol.success),
            "message": str(sol.message), "nit": int(sol.nit), "nfev": counter["n"]}


# --- the paper's DE: eqs 24-31 ------------------------------------------------------------------

def paper_cycle(lengths_mm, theta2):
    """theta4 (interior and eqs 8-9 conventions), gamma (deg) and the arccos argument of
    gamma (eq 5) at each crank angle, for each column of ``lengths_mm`` (4, S): eqs 1-9 as
    printed, with the real part of the complex arccos (= arccos of the clipped argument)
    where the linkage does not assemble. Shapes (S, N)."""
    r1, r2, r3, r4 = (np.asarray(v, dtype=float)[:, None] for v in np.asarray(lengths_mm, dtype=float))
    theta2 = np.mod(np.asarray(theta2, dtype=float), 2 * np.pi)[None, :]
    with np.errstate(all="ignore"):
        s = np.maximum(diagonal(r1, r2, theta2), 1e-12)  # s = 0 only for r1 = r2 at theta2 = 0
        z_gamma = (r4**2 + r3**2 - s**2) / (2 * r4 * r3)  # eq 5
        z_lambda = (r4**2 + s**2 - r3**2) / (2 * r4 * s)  # eq 4
        z_beta = (r1**2 + s**2 - r2**2) / (2 * r1 * s)  # eq 2
    beta = np.arccos(np.clip(z_beta, -1.0, 1.0))
    lam = np.arccos(np.clip(z_lambda, -1.0, 1.0))
    upper = theta2 < np.pi
    theta4 = np.where(upper, np.pi - lam - beta, np.pi - lam + beta)  # eqs 8-9
    return {"theta4_eq8_9_deg": np.degrees(theta4), "theta4_interior_deg": np.degrees(np.pi - theta4),
            "gamma_deg": np.degrees(np.arccos(np.clip(z_gamma, -1.0, 1.0))), "z_gamma": z_gamma}


def matlab_acos_imag(z):
    """imag(acos(z)) for real z as MATLAB computes it, acos(z) = -i log(z + i sqrt(1 - z^2)):
    +acosh(z) for z > 1, -acosh(-z) for z < -1, 0 inside [-1, 1]."""
    z = np.asarray(z, dtype=float)
    return np.where(z > 1, np.arccosh(np.maximum(z, 1.0)),
                    np.where(z < -1, -np.arccosh(np.maximum(-z, 1.0)), 0.0))


def paper_terms(lengths_mm, reading: PaperReading, theta2, config: ProblemConfig | None = None,
                fo_convention: str = "interior", weights=None) -> dict:
    """The terms of eq 31 for each column of ``lengths_mm`` (4, S): FO (deg), h1, h2, h3,
    g1 and the pseudo-objective ``F``, in the named reading (module docstring)."""
    if reading not in PAPER_READINGS:
        raise ValueError(f"reading = {reading!r}: expected one of {PAPER_READINGS}")
    if fo_convention not in ("interior", "eq8_9"):
        raise ValueError(f"fo_convention = {fo_convention!r}: expected 'interior' or 'eq8_9'")
    config = config or ProblemConfig(objective="paper")
    target, g_lo, g_hi = config.target_range_deg, config.transmission_min_deg, config.transmission_max_deg
    band = g_hi - g_lo  # 120 deg by default: the normaliser of eq 26
    c = paper_cycle(lengths_mm, theta2)
    t4, gamma, z = c["theta4_interior_deg"], c["gamma_deg"], c["z_gamma"]
    swing_t4 = t4.max(axis=1) - t4.min(axis=1)
    swing_g = gamma.max(axis=1) - gamma.min(axis=1)
    if reading == "printed":
        h1 = np.abs(matlab_acos_imag(z).max(axis=1))
        h2 = np.abs(swing_t4) / target
        h3 = np.abs(swing_g) / band
        g1 = -gamma.min(axis=1) / g_lo
    else:
        h1 = np.arccosh(np.maximum(1.0, np.abs(z).max(axis=1)))
        h2 = np.abs(swing_t4 - target) / target
        h3 = np.maximum(0.0, gamma.max(axis=1) - g_hi) / band
        g1 = 1.0 - gamma.min(axis=1) / g_lo
    fo_angle = t4 if fo_convention == "interior" else c["theta4_eq8_9_deg"]
    fo = np.abs(fo_angle.min(axis=1))
    w = PAPER_WEIGHTS[reading] if weights is None else tuple(weights)
    eps = PAPER_PENALTY_FLOOR
    total = fo + sum(wj * np.maximum(eps, cj) ** 2 for wj, cj in zip(w, (h1, h2, h3, g1)))
    return {"FO": fo, "h1": h1, "h2": h2, "h3": h3, "g1": g1, "F": total,
            "rocker_swing_deg": swing_t4, "gamma_min_deg": gamma.min(axis=1),
            "gamma_max_deg": gamma.max(axis=1)}


@dataclass(frozen=True, eq=False)
class PaperPseudoObjective:
    """Eq 31 as scipy's objective (vectorised); pure and picklable."""

    reading: str
    theta2: np.ndarray
    config: ProblemConfig
    fo_convention: str = "interior"
    weights: tuple | None = None

    def __call__(self, x):
        cols, one = _columns(x)
        f = paper_terms(cols, self.reading, self.theta2, self.config, self.fo_convention, self.weights)["F"]
        f = np.where(np.isfinite(f), f, 1e12)
        return float(f[0]) if one else f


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
    reading : "printed" or "intended" (module docstring).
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
    bounds = _bounds(config)
    init = paper_population(seed, bounds, population)
    vectorized = workers == 1
    counted = _Counted(fn) if vectorized else fn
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
    constraints = _constraint_table(x, config, design) if check.grashof == "crank-rocker" else {}
    return DesignResult(
        solver=f"de-paper-{reading}", objective=config.objective, x=tuple(float(v) for v in x),
        fun=check.fun, success=success, converged=converged,
        status="converged" if converged else ("maxiter" if res.nit >= maxiter else "failed"),
        message=message, nit=int(res.nit), nfev=int(nfev), wall_time_s=wall, seed=seed,
        max_violation=check.max_violation, verify_tolerance=check.tolerance,
        rocker_range_deg=check.rocker_range_deg,
        transmission_angle_extremes_deg=check.transmission_angle_extremes_deg,
        constraints=constraints, active=_active(constraints) if constraints else (),
        extra={"reading": reading, "pseudo_objective": terms["F"], "terms": terms,
               "weights": list(fn.weights or PAPER_WEIGHTS[reading]), "fo_convention": fo_convention,
               "population": pop, "generations": int(res.nit), "scipy_nfev": int(res.nfev),
               "grashof": check.grashof, "worst_group": check.worst_group,
               "maxiter": maxiter, "tol": tol, "points": config.points,
               "scipy_message": str(res.message)})


# --- the paper's section stage: eqs 27-28, 32-33 --------------------------------------------------

SECTION_BOUNDS_MM = ((6.35, 50.8), (6.35, 50.8), (0.5, 5.0))  # width, height, wall: 1/4"-2" tubes


@dataclass(frozen=True)
class SectionDEResult:
    """The section stage's outcome: tube width/height/wall (mm), its largest stress."""

    reading: str
    x: tuple  # width, height, wall, mm
    max_stress_mpa: float
    area_mm2: float
    pseudo_objective: float
    terms: dict
    at_upper_bounds: bool
    success: bool
    message: str
    nit: int
    nfev: int
    wall_time_s: float
    seed: int
    population: int
    bounds_mm: tuple = field(default=SECTION_BOUNDS_MM)

    def to_dict(self) -> dict:
        from dataclasses import asdict

        return asdict(self)


def _section_stresses(lengths_mm, design: Design, w, h, t, theta2, reading: str):
    """Max |stress| (MPa) per link over the cycle for each tube (w, h, t in mm, arrays)."""
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    k = smooth_form(*r, theta2)
    fx, fy = design.load.components_n
    forces = pin_forces(r[1], r[3], theta2, k["theta3"], k["theta4"], fx, fy, design.load.arm_m)
    w, h, t = (np.asarray(v, dtype=float)[:, None] for v in (w, h, t))
    area_mm2 = w * h - (w - 2 * t) * (h - 2 * t)
    inertia_mm4 = (w * h**3 - (w - 2 * t) * (h - 2 * t) ** 3) / 12.0
    if reading == "printed":  # eqs 14-16 as printed, in N and mm (MPa)
        s = printed_stresses({kk: (np.asarray(v[0])[None, :], np.asarray(v[1])[None, :])
                              for kk, v in forces.items() if isinstance(v, tuple)},
                             theta2[None, :], area_mm2, inertia_mm4, h)
        return {link: np.max(np.abs(v[2]), axis=1) for link, v in s.items()}, area_mm2[:, 0]
    f2 = {kk: ((np.asarray(v[0])[None, :], np.asarray(v[1])[None, :]) if isinstance(v, tuple)
               else np.asarray(v)[None, :]) for kk, v in forces.items()}
    s = beam_stresses(f2, r[1], r[3], theta2[None, :], k["theta4"][None, :], (fx, fy), design.load.arm_m,
                      area_mm2 * 1e-6, inertia_mm4 * 1e-12, h * 0.5e-3)
    return {link: np.max(np.abs(v), axis=1) / 1e6 for link, v in s.items()}, area_mm2[:, 0]


def section_terms(x_cols, reading: str, lengths_mm, design: Design, theta2, config: ProblemConfig) -> dict:
    """Eq 33's terms for each column (width, height, wall in mm) of ``x_cols`` (3, S)."""
    w, h, t = np.asarray(x_cols, dtype=float)
    stresses, area = _section_stresses(lengths_mm, design, w, h, t, theta2, reading)
    fo = np.max(np.stack(list(stresses.values())), axis=0)  # eq 32
    hollow = np.maximum(0.0, 2 * t / np.minimum(w, h) - 0.999)  # the tube must have a hole
    link = paper_terms(np.asarray(lengths_mm, dtype=float)[:, None], reading, theta2, config)
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    k = smooth_form(*r, theta2)
    fx, fy = design.load.components_n
    fr = pin_forces(r[1], r[3], theta2, k["theta3"], k["theta4"], fx, fy, design.load.arm_m)
    h4 = float(np.max(np.abs(2 * fr["F32"][1] + 2 * fr["F43"][1] + 2 * fr["F14"][1])))  # eq 27
    h5 = float(np.max(np.abs(2 * fr["F32"][0] + 2 * fr["F43"][0] + 2 * fr["F14"][0])))  # eq 28
    eps = PAPER_PENALTY_FLOOR
    const = {j: float(link[j][0]) for j in ("h1", "h2", "h3", "g1")}
    if reading == "printed":
        penalty = (1000 * max(eps, const["h1"]) ** 2 + sum(max(eps, const[j]) ** 2 for j in ("h2", "h3", "g1"))
                   + max(eps, h4) ** 2 + max(eps, h5) ** 2)
        total = fo + penalty + 1e6 * hollow
    else:  # least area under the stress limit (beam reading)
        allowable = design.allowable_stress_pa / 1e6
        total = area + 1000 * np.maximum(eps, fo / allowable - 1.0) ** 2 + 1e6 * hollow
    return {"F": total, "FO": fo, "area_mm2": area, "h4": h4, "h5": h5, **const,
            **{f"stress_{k}_mpa": v for k, v in stresses.items()}}


@dataclass(frozen=True, eq=False)
class _SectionObjective:
    reading: str
    lengths_mm: tuple
    design: Design
    theta2: np.ndarray
    config: ProblemConfig

    def __call__(self, x):
        cols, one = _columns(x)
        f = section_terms(cols, self.reading, self.lengths_mm, self.design, self.theta2, self.config)["F"]
        f = np.where(np.isfinite(f), f, 1e12)
        return float(f[0]) if one else f


def solve_paper_section_de(reading: PaperReading, lengths_mm=(280.0, 104.0, 235.0, 164.0),
                           design: Design | None = None, seed: int = 0, *,
                           config: ProblemConfig | None = None, bounds_mm=SECTION_BOUNDS_MM,
                           maxiter: int = 1000, tol: float = 1e-8) -> SectionDEResult:
    """The paper's second DE stage (eqs 32-33) for fixed lengths: tube width, height and
    wall (mm) within ``bounds_mm``, population 50. As printed, F_t = max stress + terms that
    do not depend on the section (module docstring): the DE runs to the largest tube."""
    if reading not in PAPER_READINGS:
        raise ValueError(f"reading = {reading!r}: expected one of {PAPER_READINGS}")
    design = design or Design()
    config = config or ProblemConfig(objective="paper")
    theta2 = crank_grid(config.points)
    fn = _SectionObjective(reading, tuple(float(v) for v in lengths_mm), design, theta2, config)
    counted = _Counted(fn)
    init = paper_population(seed, bounds_mm)
    t0 = time.perf_counter()
    res = differential_evolution(counted, list(bounds_mm), init=init, seed=seed, maxiter=maxiter, tol=tol,
                                 polish=False, vectorized=True, updating="deferred")
    wall = time.perf_counter() - t0
    x = np.asarray(res.x, dtype=float)
    terms = {k: float(np.ravel(v)[0]) for k, v in section_terms(x[:, None], reading, fn.lengths_mm, design,
                                                                 theta2, config).items()}
    # within 1 % of the upper bounds: the constant h4^2 + h5^2 (~2.6e5 for the paper's design)
    # dwarfs FO (~0.1 MPa), so scipy's relative tol stops the search just short of the corner
    upper = bool(np.all(x >= 0.99 * np.array([b[1] for b in bounds_mm])))
    try:
        TubeSection(x[0] / 1000, x[1] / 1000, x[2] / 1000)
        valid = True
    except ValueError:
        valid = False
    return SectionDEResult(
        reading=reading, x=tuple(float(v) for v in x), max_stress_mpa=terms["FO"], area_mm2=terms["area_mm2"],
        pseudo_objective=terms["F"], terms=terms, at_upper_bounds=upper,
        success=bool(res.success) and valid, message=str(res.message), nit=int(res.nit),
        nfev=counted.individuals, wall_time_s=wall, seed=seed, population=int(res.population.shape[0]),
        bounds_mm=tuple(tuple(b) for b in bounds_mm))
