"""One result type for every solver, with scipy.optimize.OptimizeResult's field names:
:class:`SolveResult` holds the fields and the JSON every result shares, :class:`DesignResult`
(one linkage) and :class:`solvers.multi_setting_result.MultiSettingResult` (the cohort device)
add their own.

``success`` means the solver converged *and* the design passed the fine-grid check with the
numpy model (:mod:`solvers.verify`); ``converged`` is the solver's own verdict alone.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace

import numpy as np

from formulation.problem import ROW_BOUNDS, row_names
from formulation.time_ratio import stroke_times_mm

from .json_data import SOLVER_ROWS, jsonable


NO_OPTIMUM = "no_optimum"  # the status of a result whose problem has no optimum


def active_names(constraints: dict, tolerance: float) -> tuple:
    """Names of the rows within ``tolerance`` of a bound; ``constraints`` maps a group to
    its row values (normalised: 0 is the limit). Group by group, rows in order; NaN rows
    are never active."""
    out = []
    for group, values in constraints.items():
        lo, hi = ROW_BOUNDS[group]
        v = np.asarray(values, dtype=float).ravel()
        with np.errstate(invalid="ignore"):  # inf - inf at an infinite bound: NaN, not active
            near = (np.abs(v - lo) <= tolerance) | (np.abs(v - hi) <= tolerance)
        hits = np.flatnonzero(near)
        if hits.size == 0:
            continue
        if v.size == 1:
            out += row_names(group, 1)
        else:  # row_names' "group[k]", only for the active rows
            out += [f"{group}[{k}]" for k in hits.tolist()]
    return tuple(out)


@dataclass(frozen=True)
class SolveResult:
    """The fields every solver's result has, scipy's OptimizeResult names plus where it
    started and how it was checked, and their JSON (:meth:`to_dict`), written once for
    :class:`DesignResult` (one linkage) and :class:`solvers.multi_setting_result.MultiSettingResult`
    (the cohort device): each adds its own fields and :meth:`derived` values."""

    solver: str
    objective: str
    x: tuple  # the design's variables, mm
    fun: float  # objective in its reporting unit (deg, N m or mm), recomputed on the fine grid
    success: bool
    converged: bool
    status: str
    message: str
    nit: int
    nfev: int
    wall_time_s: float
    x0: tuple | None = None  # start, mm
    seed: int | None = None
    verify_tolerance: float = 0.0
    extra: dict = field(default_factory=dict, repr=False)

    def derived(self) -> dict:
        """Values computed from the fields, written by :meth:`to_dict` after them."""
        return {}

    def to_dict(self, with_constraints: bool = False) -> dict:
        """Every field as JSON data (:func:`solvers.json_data.jsonable`; the constraint rows
        only ``with_constraints``), then :meth:`derived`."""
        d = jsonable(self, rows=with_constraints)
        d.update(jsonable(self.derived()))
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(**kw))


@dataclass(frozen=True)
class DesignResult(SolveResult):
    """One linkage's result; ``x`` = link lengths r1..r4, mm."""

    max_violation: float = math.inf  # fine grid, normalised units (0 = on the limit)
    rocker_range_deg: float = math.nan  # closed form (dead centres)
    transmission_angle_extremes_deg: tuple = (math.nan, math.nan)
    constraints: dict = field(default_factory=dict, repr=False, metadata={SOLVER_ROWS: True})  # group -> list
    active: tuple = ()  # names of active rows at the solver's grid, e.g. "transmission_min[0]"

    def named_constraints(self) -> dict:
        """Every constraint row's value by name, ``{"transmission_min[137]": 0.21, ...}``
        (the solver's grid; one-row groups keep their bare name)."""
        return {name: v for group, values in self.constraints.items()
                for name, v in zip(row_names(group, len(values)), values)}

    @property
    def lengths_mm(self) -> list[float]:
        return [float(v) for v in self.x]

    @property
    def stroke_times(self) -> dict:
        """The time ratio of the design ``x`` and its slow stroke
        (:func:`formulation.time_ratio.stroke_times`; NaN and None when ``x`` is not a
        crank-rocker, e.g. where a failed solve stopped)."""
        return stroke_times_mm(self.x)

    @property
    def time_ratio(self) -> float:
        return self.stroke_times["time_ratio"]

    def derived(self) -> dict:
        times = self.stroke_times
        return {"lengths_mm": self.lengths_mm, "time_ratio": times["time_ratio"], "slow_stroke": times["slow_stroke"]}


def without_optimum(result: "DesignResult", config) -> "DesignResult":
    """``result`` as it is, or, when ``config`` (a ProblemConfig) has no optimum
    (:func:`formulation.time_ratio.unbounded_optimum_reason`), marked as no success:
    status ``no_optimum``, the reason in the message, the design kept as the best point of
    the length box (``extra["box_optimum"]``: whether the solver's own verdict was success)."""
    reason = config.unbounded_optimum_reason
    if reason is None or result.status == NO_OPTIMUM:
        return result
    return replace(result, success=False, status=NO_OPTIMUM,
                   message=f"{reason}; the solver's answer, a point of the box: {result.message}",
                   extra={**result.extra, "box_optimum": result.success})
