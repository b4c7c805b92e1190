"""Grashof classification of a four-bar and the crank-rocker conditions.

With s, l the shortest and longest links and p, q the others, the linkage has a fully
rotating link iff s + l <= p + q (Grashof). The crank r2 turns fully iff the three linear
inequalities r2 + ri <= rj + rk hold for every choice of ri among {r1, r3, r4}; they also
imply that r2 is the shortest link. Equality is the change-point case, where the linkage
can fold flat and lock.
"""
from __future__ import annotations

from enum import Enum

from .design import DesignError, LinkLengths


class GrashofClass(str, Enum):
    CRANK_ROCKER = "crank-rocker"
    DOUBLE_CRANK = "double-crank"
    GRASHOF_DOUBLE_ROCKER = "grashof-double-rocker"
    ROCKER_CRANK = "rocker-crank"
    CHANGE_POINT = "change-point"
    TRIPLE_ROCKER = "triple-rocker"


class NotACrankRocker(DesignError):
    """The crank r2 cannot make full turns; the message names the failed condition."""


_NAMES = ("ground r1", "crank r2", "coupler r3", "rocker r4")


def crank_rotation_margins(r1, r2, r3, r4):
    """The three crank-rotatability conditions as margins m >= 0 (same units as r).

    ``[r3 + r4 - r1 - r2, r1 + r4 - r2 - r3, r1 + r3 - r2 - r4]``; linear, so usable as
    NLP rows. All positive means a crank-rocker or a double crank (r1 = r2 shortest).
    """
    return [r3 + r4 - r1 - r2, r1 + r4 - r2 - r3, r1 + r3 - r2 - r4]


def classify(lengths: LinkLengths, rel_tol: float = 1e-12) -> GrashofClass:
    """Grashof class of the linkage, with the crank r2 as the input link."""
    r = lengths.as_array()
    order = sorted(range(4), key=lambda i: r[i])
    s, l = r[order[0]], r[order[-1]]
    p_q = r.sum() - s - l
    tol = rel_tol * r.sum()
    if abs((s + l) - p_q) <= tol:
        return GrashofClass.CHANGE_POINT
    if s + l > p_q:
        return GrashofClass.TRIPLE_ROCKER
    shortest = order[0]
    return {0: GrashofClass.DOUBLE_CRANK, 1: GrashofClass.CRANK_ROCKER,
            2: GrashofClass.GRASHOF_DOUBLE_ROCKER, 3: GrashofClass.ROCKER_CRANK}[shortest]


def describe_failure(lengths: LinkLengths) -> str | None:
    """Why the linkage is not a crank-rocker, with its numbers in mm; None if it is one."""
    cls = classify(lengths)
    if cls is GrashofClass.CRANK_ROCKER:
        return None
    r = [1000.0 * v for v in lengths.as_array()]
    order = sorted(range(4), key=lambda i: r[i])
    s, l = r[order[0]], r[order[-1]]
    pq = sum(r) - s - l
    head = f"not a crank-rocker ({cls.value})"
    if cls is GrashofClass.TRIPLE_ROCKER:
        return f"{head}: s + l = {s + l:.6g} mm > p + q = {pq:.6g} mm, so no link turns fully"
    if cls is GrashofClass.CHANGE_POINT:
        return (f"{head}: s + l = {s + l:.6g} mm = p + q = {pq:.6g} mm, the linkage folds flat "
                "and locks at its change point")
    return (f"{head}: the shortest link is the {_NAMES[order[0]]} = {r[order[0]]:.6g} mm, "
            f"the crank r2 = {r[1]:.6g} mm must be the shortest")


def require_crank_rocker(lengths: LinkLengths) -> LinkLengths:
    """Return ``lengths`` unchanged, or raise :class:`NotACrankRocker` naming the condition."""
    why = describe_failure(lengths)
    if why is not None:
        raise NotACrankRocker(why)
    return lengths
