"""The independent check every returned design goes through: the numpy model on a fine
crank grid (0.01 deg steps by default), all constraint groups, the exact range."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formulation.design import MAX_LINK_LENGTH_M, Design, LinkLengths
from formulation.grashof import GrashofClass, classify
from formulation.kinematics import rocker_range, transmission_angle_extremes
from formulation.problem import (LENGTH_SCALE_M, ProblemConfig, evaluate_rows, max_violation, objective_value,
                                 parameter_vector)

FINE_STEP_DEG = 0.01
VERIFY_TOLERANCE = 1e-4  # normalised rows: 1e-4 rad of gamma, 0.01 % of the stress limit


@dataclass(frozen=True)
class Verification:
    feasible: bool
    max_violation: float
    worst_group: str | None
    fun: float
    rocker_range_deg: float
    transmission_angle_extremes_deg: tuple
    grashof: str
    tolerance: float


def fine_grid(step_deg: float = FINE_STEP_DEG) -> np.ndarray:
    n = int(round(360.0 / step_deg))
    return np.arange(n) * (2 * np.pi / n)


def verify(lengths_mm, config: ProblemConfig, design: Design | None = None,
           tolerance: float = VERIFY_TOLERANCE, step_deg: float = FINE_STEP_DEG) -> Verification:
    """Check a design on the fine grid; never raises for a bad design, reports it."""
    design = design or Design()
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    nan2 = (math.nan, math.nan)
    if r.shape != (4,) or not np.all(np.isfinite(r)) or np.any(r <= 0) or np.any(r > MAX_LINK_LENGTH_M):
        return Verification(False, math.inf, "lengths", math.nan, math.nan, nan2, "invalid", tolerance)
    cls = classify(LinkLengths(*r))
    if cls is not GrashofClass.CRANK_ROCKER:
        return Verification(False, math.inf, "grashof", math.nan, math.nan, nan2, cls.value, tolerance)
    p = parameter_vector(config, design)
    theta2 = fine_grid(step_deg)
    with np.errstate(invalid="ignore"):
        rows = evaluate_rows(r, p, config, theta2)
    worst, worst_group = 0.0, None
    for g, v in rows.items():
        one = max_violation({g: v})
        if one > worst:
            worst, worst_group = one, g
    # the length bounds, in the grashof rows' units (lengths / LENGTH_SCALE_M)
    lo, hi = config.lower_mm / 1000.0, config.upper_mm / 1000.0
    bounds = float(np.max(np.maximum(lo - r, r - hi))) / LENGTH_SCALE_M
    if config.rocker_min_mm is not None:
        bounds = max(bounds, (config.rocker_min_mm / 1000.0 - r[3]) / LENGTH_SCALE_M)
    if bounds > worst:
        worst, worst_group = bounds, "bounds"
    g_lo, g_hi = transmission_angle_extremes(*r)
    return Verification(
        feasible=bool(worst <= tolerance),
        max_violation=float(worst),
        worst_group=worst_group,
        fun=float(objective_value(r, p, config.objective, theta2)),
        rocker_range_deg=math.degrees(float(rocker_range(*r))),
        transmission_angle_extremes_deg=(math.degrees(float(g_lo)), math.degrees(float(g_hi))),
        grashof=cls.value,
        tolerance=tolerance,
    )
