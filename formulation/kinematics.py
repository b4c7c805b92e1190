"""Position kinematics of the crank-rocker, paper section 3.1, eqs (1)-(9).

Symbols (paper, Figure 2): r1 ground O2O4 along +X2, r2 crank O2A, r3 coupler AB, r4
rocker O4B; theta2 crank angle; s = |AO4| the diagonal (eq 1); beta the angle at O4
between O4O2 and O4A (eq 2); psi the angle at A between AO4 and AB (eq 3); lambda the
angle at O4 between O4A and O4B (eq 4); gamma the transmission angle at B between the
coupler and the rocker (eq 5, taken in [0, pi]: the sign in eq 5 only names the branch).

Two forms of the same equations:

* :func:`paper_form` is eqs 1-9 as printed, with the branch switch at theta2 = 180 deg.
  It is not differentiable at theta2 = 0 and 180 deg: beta = arccos(+-1) there.
* :func:`smooth_form` is the same branch written with one atan2: phi = pi - atan2(r2 sin
  theta2, r1 - r2 cos theta2) is the direction of O4A in (90, 270) deg (r1 - r2 cos theta2 > 0,
  so no branch cut is crossed), equal to 180 deg - beta above the ground line
  and 180 deg + beta below it, so eqs 8-9 become theta4 = phi - lambda and eqs 6-7 become
  theta3 = phi - 180 deg + psi. On a crank-rocker the arccos arguments of psi, lambda and
  gamma stay strictly inside (-1, 1) and A never reaches O4 (r2 < r1), so every quantity is
  smooth for all theta2: this is the form the NLP uses.

Angle conventions for the rocker (docs/MODEL.md): ``"eq8_9"`` is theta4 of eqs 8-9,
measured at O4 from +X2 counter-clockwise. The paper *reports* (section 5) extremes of
96.02 deg and 16.33 deg for its design; those are 180 deg - theta4, the interior angle
between the rocker and the ground line O4O2 (lambda + beta / lambda - beta). That
convention is ``"interior"``. Ranges are equal in both.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from . import backend as bk
from .design import LinkLengths

RockerConvention = Literal["eq8_9", "interior"]
ROCKER_CONVENTIONS: tuple[str, ...] = ("eq8_9", "interior")


def diagonal(r1, r2, theta2):
    """Eq (1): s, the distance from the crank pin A to the rocker pivot O4."""
    return bk.sqrt(r1**2 + r2**2 - 2 * r1 * r2 * bk.cos(theta2))


def _law_of_cosines_angle(adjacent_a, adjacent_b, opposite):
    return bk.arccos((adjacent_a**2 + adjacent_b**2 - opposite**2) / (2 * adjacent_a * adjacent_b))


def transmission_angle(r1, r2, r3, r4, theta2):
    """Eq (5): gamma in [0, pi], the angle at B between coupler and rocker."""
    return _law_of_cosines_angle(r3, r4, diagonal(r1, r2, theta2))


def paper_form(r1, r2, r3, r4, theta2):
    """Eqs (1)-(9) as printed. ``theta2`` in radians, any array; returns a dict of arrays."""
    theta2 = np.mod(np.asarray(theta2, dtype=float), 2 * np.pi)
    s = diagonal(r1, r2, theta2)
    beta = _law_of_cosines_angle(r1, s, r2)
    psi = _law_of_cosines_angle(r3, s, r4)
    lam = _law_of_cosines_angle(r4, s, r3)
    gamma = _law_of_cosines_angle(r4, r3, s)
    upper = theta2 < np.pi
    theta3 = np.where(upper, psi - beta, psi + beta)
    theta4 = np.where(upper, np.pi - lam - beta, np.pi - lam + beta)
    return {"s": s, "beta": beta, "psi": psi, "lambda": lam, "gamma": gamma,
            "theta3": theta3, "theta4": theta4}


def smooth_form(r1, r2, r3, r4, theta2):
    """theta3, theta4, gamma of eqs (1)-(9), smooth in theta2 and in the lengths.

    Works on numpy arrays and CasADi symbols. theta3 and theta4 are continuous angles
    (not wrapped to [0, 2 pi)); gamma is in [0, pi].
    """
    ax, ay = r2 * bk.cos(theta2), r2 * bk.sin(theta2)
    # r1 - ax > 0 on a crank-rocker (r2 < r1), so this atan2 never meets its branch cut:
    # phi stays in (pi/2, 3 pi/2) and theta3, theta4 are continuous through theta2 = 0, pi.
    phi = np.pi - bk.arctan2(ay, r1 - ax)
    s = bk.sqrt((ax - r1) ** 2 + ay**2)
    lam = _law_of_cosines_angle(r4, s, r3)
    psi = _law_of_cosines_angle(r3, s, r4)
    gamma = _law_of_cosines_angle(r3, r4, s)
    return {"theta3": phi - np.pi + psi, "theta4": phi - lam, "gamma": gamma}


def to_convention(theta4, convention: RockerConvention = "eq8_9"):
    """Express a rocker angle (eqs 8-9, radians) in the named convention."""
    if convention == "eq8_9":
        return theta4
    if convention == "interior":
        return np.pi - theta4
    raise ValueError(f"convention = {convention!r}: expected one of {ROCKER_CONVENTIONS}")


def dead_centre_rocker_angles(r1, r2, r3, r4):
    """theta4 (eqs 8-9 convention) at the two dead centres, where crank and coupler are
    collinear: extended (|O2B| = r2 + r3, the smaller theta4) and folded (|O2B| = r3 - r2).

    On the branch of eqs 6-9, B lies above the ground line at both, so theta4 = pi - the
    triangle angle at O4 of (O2, O4, B). Smooth; numpy or CasADi.
    """
    extended = np.pi - _law_of_cosines_angle(r1, r4, r2 + r3)
    folded = np.pi - _law_of_cosines_angle(r1, r4, r3 - r2)
    return extended, folded


def rocker_range(r1, r2, r3, r4):
    """Exact rocker swing (radians): difference of the dead-centre angles. Smooth."""
    extended, folded = dead_centre_rocker_angles(r1, r2, r3, r4)
    return folded - extended


def dead_centre_crank_angles(r1, r2, r3, r4):
    """theta2 (radians) at the extended and folded dead centres."""
    extended = _law_of_cosines_angle(r1, r2 + r3, r4)
    folded = np.pi + _law_of_cosines_angle(r1, r3 - r2, r4)
    return extended, folded


def transmission_angle_extremes(r1, r2, r3, r4):
    """(gamma_min, gamma_max), radians: at theta2 = 0 (s = r1 - r2) and 180 deg (s = r1 + r2)."""
    return (_law_of_cosines_angle(r3, r4, r1 - r2), _law_of_cosines_angle(r3, r4, r1 + r2))


@dataclass(frozen=True)
class DeadCentres:
    """Closed-form rocker extremes of a crank-rocker, in degrees."""

    theta2_extended_deg: float
    theta2_folded_deg: float
    theta4_extended_deg: float  # eqs 8-9 convention: the minimum of theta4
    theta4_folded_deg: float  # the maximum of theta4

    @property
    def range_deg(self) -> float:
        return self.theta4_folded_deg - self.theta4_extended_deg

    def extremes_deg(self, convention: RockerConvention = "eq8_9") -> tuple[float, float]:
        """(min, max) of the rocker angle in the named convention."""
        a, b = (math.degrees(to_convention(math.radians(v), convention))
                for v in (self.theta4_extended_deg, self.theta4_folded_deg))
        return (min(a, b), max(a, b))


def dead_centres(lengths: LinkLengths) -> DeadCentres:
    r = lengths.as_array()
    t2e, t2f = dead_centre_crank_angles(*r)
    t4e, t4f = dead_centre_rocker_angles(*r)
    return DeadCentres(*(math.degrees(float(v)) for v in (t2e, t2f, t4e, t4f)))


def joint_positions(r1, r2, r3, r4, theta2):
    """Joint coordinates O2, A, B, O4 (m) at each crank angle, numpy; shape (n, 4, 2)."""
    theta2 = np.atleast_1d(np.asarray(theta2, dtype=float))
    k = smooth_form(r1, r2, r3, r4, theta2)
    a = np.stack([r2 * np.cos(theta2), r2 * np.sin(theta2)], axis=-1)
    b = a + r3 * np.stack([np.cos(k["theta3"]), np.sin(k["theta3"])], axis=-1)
    o2 = np.zeros_like(a)
    o4 = np.broadcast_to(np.array([r1, 0.0]), a.shape)
    return np.stack([o2, a, b, o4], axis=1)
