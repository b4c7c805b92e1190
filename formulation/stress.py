"""Link stresses, paper section 3.2, eqs (14)-(16), in two readings.

``"printed"`` is eqs 14-16 as printed: for every link i,
    sigma_N = (F_xi cos theta2 + F_yi sin theta2) / A,
    sigma_B = (F_xi cos theta2 + F_yi sin theta2) d / (2 I),   sigma = sigma_N + sigma_B,
with the pin forces F12 (ground r1), F32 (crank r2), F43 (coupler r3), F14 (rocker r4).
Eq 15 has no arm: force * length / length^4 is not a stress. Evaluated in N and mm, the
unit system in which eq 14 reads in MPa, sigma_B comes out in "MPa per mm"; we report that
number as printed and never use it to size anything. Eq 14 also projects every link's force
on the crank direction theta2, where the link's own direction was surely meant.

``"beam"`` is the dimensionally correct reading: each link is a straight bar of the tube
section, sigma = |N| / A + |M| c / I with N the axial force, M the largest bending moment
(a force times an arm) and c = d / 2:

* crank r2: N = F32 . e2, M = |F32 . n2| r2 = |T| (the torque is carried by bending at O2);
* coupler r3: a two-force member, N = its tension, M = 0;
* rocker r4: pinned at O4, loaded by F_E at r_E and by the coupler at r4; the far load
  (the coupler if r_E < r4, else F_E) gives M = |V_far| |r4 - r_E| at the nearer point and
  N = max(|F14 . e4|, |F_far . e4|);
* ground r1: the frame is taken as supported by the base along its length, so only the tie
  force between the pivots loads it: N = |F12x|, M = 0.
"""
from __future__ import annotations

from typing import Literal

from . import backend as bk

StressReading = Literal["printed", "beam"]
STRESS_READINGS = ("printed", "beam")
LINKS = ("ground", "crank", "coupler", "rocker")


def _axial(force, direction):
    """The force's component along the link, ``direction`` = (cos, sin) of its angle."""
    return force[0] * direction[0] + force[1] * direction[1]


def _transverse(force, direction):
    return -force[0] * direction[1] + force[1] * direction[0]


def printed_stresses(forces, theta2, area_mm2, second_moment_mm4, depth_mm):
    """Eqs 14-16 as printed, in N and mm; returns {link: (sigma_N, sigma_B, sigma_r)}."""
    out = {}
    for link, key in zip(LINKS, ("F12", "F32", "F43", "F14")):
        fx, fy = forces[key]
        projected = fx * bk.cos(theta2) + fy * bk.sin(theta2)
        sigma_n = projected / area_mm2
        sigma_b = projected * depth_mm / (2 * second_moment_mm4)
        out[link] = (sigma_n, sigma_b, sigma_n + sigma_b)
    return out


def beam_resultants(forces, r2, r4, theta2, theta4, load, arm):
    """The largest |axial force| (N) and |bending moment| (N m) of each link, the section
    aside; numpy or CasADi. ``forces`` is :func:`formulation.statics.pin_forces` output,
    ``load`` the applied (F_Ex, F_Ey). Returns {link: (N, M)}."""
    f32, f14 = forces["F32"], forces["F14"]
    f34 = (-forces["F43"][0], -forces["F43"][1])
    # each link direction's cos and sin once (five projections share them)
    e2, e4 = (bk.cos(theta2), bk.sin(theta2)), (bk.cos(theta4), bk.sin(theta4))
    crank = (bk.fabs(_axial(f32, e2)), bk.fabs(_transverse(f32, e2)) * r2)
    coupler = (bk.fabs(forces["coupler_tension"]), 0 * forces["coupler_tension"])
    load_beyond = arm > r4  # F_E outside the coupler pin: it is the far force
    far = (bk.where(load_beyond, load[0], f34[0]), bk.where(load_beyond, load[1], f34[1]))
    rocker = (bk.fmax(bk.fabs(_axial(f14, e4)), bk.fabs(_axial(far, e4))),
              bk.fabs(_transverse(far, e4)) * bk.fabs(r4 - arm))
    ground = (bk.fabs(forces["F12"][0]), 0 * forces["F12"][0])
    return {"ground": ground, "crank": crank, "coupler": coupler, "rocker": rocker}


def beam_stresses(forces, r2, r4, theta2, theta4, load, arm, area, second_moment, fibre):
    """Dimensionally correct stresses (Pa) per link, sigma = N / A + M c / I; numpy or
    CasADi, SI units throughout. Returns {link: sigma}."""
    resultants = beam_resultants(forces, r2, r4, theta2, theta4, load, arm)
    return {link: n / area + m * fibre / second_moment for link, (n, m) in resultants.items()}
