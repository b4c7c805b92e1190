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
from dataclasses import dataclass, field, fields, is_dataclass, replace

import numpy as np

from formulation.problem import ROW_BOUNDS, row_names
from formulation.time_ratio import stroke_times_mm


NO_OPTIMUM = "no_optimum"  # the status of a result whose problem has no optimum
#: a field's metadata key: the field holds constraint rows on the solver's grid, most of a
#: result's size, written out by ``to_dict`` only when asked (``with_constraints``)
SOLVER_ROWS = "solver_rows"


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
        """Every field as JSON data (:func:`json_data`; the constraint rows only
        ``with_constraints``), then :meth:`derived`."""
        d = json_data(self, with_constraints)
        d.update(json_data(self.derived()))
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


def json_data(obj, with_rows: bool = True):
    """``obj`` as JSON data in one pass: a dataclass as the dict of its fields (a field marked
    :data:`SOLVER_ROWS` left out unless ``with_rows``, at any depth), dicts as dicts, lists,
    tuples and arrays as lists, numpy numbers as Python's, and NaN and inf as None (JSON has
    neither). The same data as ``dataclasses.asdict`` with the rows popped after, without
    its deep copy of every field, the rows it then drops included."""
    if isinstance(obj, (np.floating, float)):  # first: most of a result's numbers
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_data(v, with_rows) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_data(v, with_rows) for v in obj]
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return json_data(obj.tolist(), with_rows)
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: json_data(getattr(obj, f.name), with_rows) for f in fields(obj)
                if with_rows or not f.metadata.get(SOLVER_ROWS)}
    return obj
