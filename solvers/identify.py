"""As-built identification: the smallest length changes that make the model swing a
measured angle.

Problem: given nominal lengths r0 (m), a measured swing s* (rad) and a tolerance sigma_i
(m) per link, find

    min_dr  sum_i (dr_i / sigma_i)^2   subject to   rocker_range(r0 + dr) = s*.

With one equality constraint the minimiser of the linearised problem has a closed form
(Lagrange): dr = S g (g^T S g)^-1 (s* - s), S = diag(sigma^2), g the swing's gradient.
It is exact only to first order, so it is iterated as Gauss-Newton on the constraint
(re-linearised at each iterate r_k, the objective still measured from r0):

    dr_{k+1} = S g_k (g_k^T S g_k)^-1 (s* - s(r_k) + g_k^T dr_k)

until |s(r0 + dr) - s*| is below ``tol``. sigma_i = 0 keeps link i exact (S is never
inverted), so sigma = (0, 0, 0, 1) identifies a rocker error alone. The gradient is the
CasADi derivative of the closed-form swing (:mod:`formulation.sensitivity`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formulation.kinematics import rocker_range
from formulation.sensitivity import sensitivity


@dataclass(frozen=True)
class Identification:
    """The result, SI units: identified lengths, their change from nominal, the swing
    reached and whether it matches the target within the tolerance."""

    lengths_m: tuple
    change_m: tuple
    rocker_range_rad: float
    target_rad: float
    weighted_norm: float  # sqrt(sum (dr_i / sigma_i)^2) over the free links
    nit: int
    success: bool
    message: str


def identify_lengths(nominal_m, target_rad: float, sigma_m, tol: float = 1e-12,
                     max_iter: int = 50) -> Identification:
    """Gauss-Newton solution of the module docstring's problem; never raises for a target
    it cannot reach (``success`` False and a message), raises ValueError for bad input."""
    r0 = np.asarray(nominal_m, dtype=float)
    sigma = np.asarray(sigma_m, dtype=float)
    if r0.shape != (4,) or sigma.shape != (4,) or not (np.all(np.isfinite(r0)) and np.all(np.isfinite(sigma))):
        raise ValueError(f"nominal_m = {r0.tolist()}, sigma_m = {sigma.tolist()}: expected 4 finite values each")
    if np.any(sigma < 0) or not np.any(sigma > 0):
        raise ValueError(f"sigma_m = {sigma.tolist()}: expected >= 0 with at least one link free")
    s_mat = sigma**2
    dr = np.zeros(4)
    swing = float(rocker_range(*r0))
    message = "iteration limit"
    success = False
    nit = 0
    for nit in range(1, max_iter + 1):
        g = sensitivity(r0 + dr, 0.0, 0.0, 1.0).gradient("rocker_range")[:4]
        denom = float(g @ (s_mat * g))
        if not denom > 0:
            message = "the swing does not depend on the free links"
            break
        dr = s_mat * g * ((target_rad - swing + g @ dr) / denom)
        with np.errstate(invalid="ignore"):  # past the crank-rocker region: NaN, reported below
            swing = float(rocker_range(*(r0 + dr)))
        if not math.isfinite(swing):
            message = "left the crank-rocker region (the swing is not defined)"
            break
        if abs(swing - target_rad) <= tol:
            success, message = True, "swing matched"
            break
    free = sigma > 0
    norm = float(np.sqrt(np.sum((dr[free] / sigma[free]) ** 2)))
    return Identification(tuple(float(v) for v in r0 + dr), tuple(float(v) for v in dr), swing,
                          float(target_rad), norm, nit, success, message)
