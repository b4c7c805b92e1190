"""Singularity analysis, paper section 3.3, eqs (17)-(23), and smooth margins.

Nodes: 1 = O2, 2 = A, 3 = B, 4 = O4; links r2 (nodes 1-2), r3 (2-3), r4 (3-4). Each link's
elementary geometric matrix (eq 19) is G_e = h h^T with h = (-c, -s, c, s) of its angle
(eq 18). The global G (eq 22) assembles G_e of the three moving links over the nodal
velocities (x1, y1, x2, y2, x3, y3, x4, y4) and replaces the rows and columns of the fixed
nodes 1 and 4 by the identity.

Readings of the printed eq 22 (docs/MODEL.md): its velocity vector has 7 entries for 8
columns (x1-dot is missing); its rows 3-6 put the free 4x4 block in columns 1-4 and its
identity rows in columns 7, 8, 5, 6; assembly puts the block on (x2, y2, x3, y3) = columns
3-6 and the identities on the fixed nodes' own columns. Eigenvalues are unchanged by the
symmetric permutation that fixes this, but not by the printed column shuffle.

Closed form (derived here, checked numerically in the tests): the free block is K = M M^T,
M = [u2, h3, u4] (4x3), so G has the eigenvalues 1 (four times, fixed nodes), 0 (always:
the mechanism's one degree of freedom), 1 (always), and
    lambda_pm = (3 +- sqrt(1 + 4 (a^2 + b^2))) / 2,  a = cos(theta3 - theta2), b = cos(theta4 - theta3).
Exactly two eigenvalues vary over the cycle, as the paper says (its "1st and 7th" is the
order its eigen-solver returned). lambda_minus = 0 iff a^2 + b^2 = 2: crank, coupler and
rocker all collinear, the locked position of a change-point linkage. lambda_minus is smooth
(the square root's argument is >= 1), so it is usable as an NLP constraint.

A second smooth margin, for the crank-driven chain: the loop-closure Jacobian with respect
to the passive angles (theta3, theta4) has determinant r3 r4 sin(theta4 - theta3), which
vanishes when coupler and rocker are collinear; normalised by r3 r4 it is sin(gamma).
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from . import backend as bk

SingularityMeasure = Literal["eigenvalue", "jacobian"]
SINGULARITY_MEASURES = ("eigenvalue", "jacobian")


def element_matrix(angle):
    """Eq (19): the 4x4 elementary geometric matrix of a link at ``angle`` (numpy)."""
    h = np.array([-np.cos(angle), -np.sin(angle), np.cos(angle), np.sin(angle)])
    return np.outer(h, h)


def geometric_matrix(theta2, theta3, theta4):
    """Assembled G of eq (22) at each crank angle, numpy, shape (n, 8, 8)."""
    theta2, theta3, theta4 = (np.atleast_1d(np.asarray(t, float)) for t in (theta2, theta3, theta4))
    G = np.zeros((theta2.size, 8, 8))
    for k, angles in enumerate(zip(theta2, theta3, theta4)):
        for link, angle in enumerate(angles):  # link r2 on nodes (0,1), r3 on (1,2), r4 on (2,3)
            idx = np.r_[2 * link:2 * link + 4]
            G[k][np.ix_(idx, idx)] += element_matrix(angle)
        for fixed in (0, 1, 6, 7):  # nodes 1 (O2) and 4 (O4) do not move
            G[k][fixed, :] = 0.0
            G[k][:, fixed] = 0.0
            G[k][fixed, fixed] = 1.0
    return G


def eigenvalues(theta2, theta3, theta4):
    """Sorted eigenvalues of G at each crank angle, shape (n, 8)."""
    return np.linalg.eigvalsh(geometric_matrix(theta2, theta3, theta4))


def varying_eigenvalues(theta2, theta3, theta4):
    """Closed form (lambda_minus, lambda_plus); numpy or CasADi."""
    a = bk.cos(theta3 - theta2)
    b = bk.cos(theta4 - theta3)
    root = bk.sqrt(1 + 4 * (a**2 + b**2))
    return (3 - root) / 2, (3 + root) / 2


def loop_jacobian_margin(theta3, theta4):
    """det(d loop / d(theta3, theta4)) / (r3 r4) = sin(theta4 - theta3); numpy or CasADi."""
    return bk.sin(theta4 - theta3)


def singularity_margin(theta2, theta3, theta4, measure: SingularityMeasure = "eigenvalue"):
    """The named smooth margin: ``"eigenvalue"`` (lambda_minus of G, the paper's measure,
    in [0, 1]) or ``"jacobian"`` (sin gamma, in [-1, 1])."""
    if measure == "eigenvalue":
        return varying_eigenvalues(theta2, theta3, theta4)[0]
    if measure == "jacobian":
        return loop_jacobian_margin(theta3, theta4)
    raise ValueError(f"measure = {measure!r}: expected one of {SINGULARITY_MEASURES}")
