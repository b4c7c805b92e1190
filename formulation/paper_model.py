"""The paper's own equations in their printed form, the ones its DE evaluates (section 4):
eqs 1-9 as printed with MATLAB's complex arccos and the pseudo-objective of eq 31 (eqs
24-30), in two readings, ``"printed"`` and ``"intended"``. numpy only: they are evaluated by a population method, never
differentiated. The solver that minimises them is :mod:`solvers.de.paper`.

The pseudo-objective, eq 31: F = FO + sum_j w_j max(1e-10, c_j)^2 over c = (h1, h2, h3, g1),
evaluated on a crank grid (the paper's grid is not given). Angles in degrees (the 80, 120,
30 deg normalisers say the paper's code worked in degrees). theta4 and gamma come from eqs
1-9 as printed (:func:`paper_cycle`); where the linkage cannot assemble, the arccos
arguments leave [-1, 1] and MATLAB's complex arccos has real part arccos(clip(z)) (0 or pi),
which is what we use for theta4 and gamma; the imaginary part goes to h1. (MATLAB's max of
a complex array orders by modulus; we order real parts. It only matters where h1 > 0
already dominates.)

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
  the printed weights cannot hold the range.

The section stage, eqs 32-33, as printed (not evaluated here; :mod:`formulation.tube` sizes
the tube): variables tube width, height and wall. FO = max over links of max |sigma_ri| (eq
32); F_t adds h4 = max|2 R32y + 2 R43y + 2 R14y| and h5 (x components) to eq 31's terms (eq
33). Every penalty term depends on the lengths and the load only, none on the section, so F_t
= FO + constant. h4/h5 as printed are sums of pin-force components of three different pins,
which vanish for no linkage (with the two-force solution R32 = R43 = f, R14 = f - F_E, the sum
is 2 (3 f - F_E)); they could only have meant a force-balance residual, which a solved
equilibrium satisfies identically. The *intended* section stage is least area (mass per
length) subject to the stress limit, with the beam reading of the stresses.
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from .kinematics import diagonal
from .problem import ProblemConfig

PaperReading = Literal["printed", "intended"]
PAPER_READINGS: tuple[str, ...] = ("printed", "intended")
PAPER_PENALTY_FLOOR = 1e-10  # the max(1e-10, .) of eq 31
PAPER_WEIGHTS = {"printed": (1000.0, 1.0, 1.0, 1.0), "intended": (1000.0, 1000.0, 1000.0, 1000.0)}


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
