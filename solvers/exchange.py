"""The same design problem solved by constraint exchange, a standard method for
semi-infinite constraints: IPOPT sees the per-angle rows at only K crank angles ("slots"),
the numpy model checks every row of the full N-point grid at the answer, the worst
violated angle of each group is added to the slots, and the small NLP is re-solved (warm)
until no row of the full grid is violated.

The small NLP is built once: slot angles and a 0/1 mask per slot are NLP parameters, an
unused slot's rows are replaced by a constant that satisfies their bounds. The answer is a
design that satisfies every row of the N-point grid, so it is feasible for the full NLP of
:mod:`solvers.ipopt`, and optimal for it whenever the reduced problem's optimum is (the
reduced problem is a relaxation). If the slots run out, the full NLP is solved instead and
the result says so.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from formulation.cycle import crank_grid
from formulation.design import Design
from formulation.problem import (EPIGRAPH_OBJECTIVES, LENGTH_SCALE_M, ROW_BOUNDS, ProblemConfig,
                                 design_rows, parameter_vector, per_angle_rows,
                                 smooth_objective, violation)
from .ipopt import (ACTIVE_TOLERANCE, DEFAULT_IPOPT_OPTIONS, WARM_START_OPTIONS, IpoptDesignSolver,
                    bounds_and_start, check_start, epigraph_start, per_angle_function, solver_stats,
                    symbols, unverified_summary)
from .result import DesignResult, active_names
from .verify import verify

EXCHANGE_TOLERANCE = 1e-9  # a full-grid row violated by more than this gets its angle a slot


class ExchangeDesignSolver:
    """Constraint-exchange IPOPT solver; same ``solve`` signature and result as
    :class:`solvers.ipopt.IpoptDesignSolver`."""

    builds = 0

    def __init__(self, config: ProblemConfig | None = None, slots: int = 24,
                 max_rounds: int = 12, ipopt_options: dict | None = None):
        self.config = config or ProblemConfig()
        if isinstance(slots, bool) or not isinstance(slots, int) or slots < 4:
            raise ValueError(f"slots = {slots!r}: expected a whole number >= 4")
        self.slots, self.max_rounds = slots, max_rounds
        self.options = {**DEFAULT_IPOPT_OPTIONS, **(ipopt_options or {})}
        t0 = time.perf_counter()
        self._build()
        self.build_time_s = time.perf_counter() - t0
        self._full = None
        type(self).builds += 1

    @property
    def uses_epigraph(self) -> bool:
        return self.config.objective in EPIGRAPH_OBJECTIVES

    def _build(self):
        c, k = self.config, self.slots
        x, p = symbols(c)
        per_angle, self.groups = per_angle_function(c, x, p)
        angles, mask = ca.SX.sym("slot_theta2", k), ca.SX.sym("slot_mask", k)
        rows = per_angle.map(k)(x, p, angles.T)  # (n_groups, k)
        r = [x[i] * LENGTH_SCALE_M for i in range(4)]
        parts, lb, ub = [], [], []
        for group, value in design_rows(r, p, c.fixes_ground).items():
            values = value if isinstance(value, list) else [value]
            parts += values
            lb += [ROW_BOUNDS[group][0]] * len(values)
            ub += [ROW_BOUNDS[group][1]] * len(values)
        for i, group in enumerate(self.groups):
            lo, hi = ROW_BOUNDS[group]
            idle = 1.0 if math.isfinite(lo) else -1.0  # strictly inside the bounds
            parts += [mask[j] * rows[i, j] + (1 - mask[j]) * idle for j in range(k)]
            lb += [lo] * k
            ub += [hi] * k
        t = x[4] if self.uses_epigraph else None
        nlp = {"x": x, "p": ca.vertcat(p, angles, mask), "f": smooth_objective(r, p, c.objective, t),
               "g": ca.vertcat(*parts)}
        self._lbg, self._ubg = np.array(lb), np.array(ub)
        self._cold = ca.nlpsol("ankle_design_exchange", "ipopt", nlp, self.options)
        self._warm = ca.nlpsol("ankle_design_exchange_warm", "ipopt", nlp,
                               {**self.options, **WARM_START_OPTIONS})

    def _grid_rows(self, r, p, t, config, grid):
        """Every per-angle row (epigraph included) on the full grid, numpy."""
        with np.errstate(invalid="ignore", divide="ignore"):
            rows = per_angle_rows(r, p, grid, config.objective, config.singularity_measure, t)
        return {g: np.asarray(v, dtype=float) * np.ones_like(grid) for g, v in rows.items()}

    def solve(self, x0_mm, config: ProblemConfig | None = None, design: Design | None = None,
              seed: int | None = None, warm_start: DesignResult | None = None) -> DesignResult:
        config = config or self.config
        design = design or Design()
        if config.structure_key() != self.config.structure_key():
            raise ValueError(f"config structure {config.structure_key()} differs from the built "
                             f"NLP's {self.config.structure_key()}: build another solver")
        if warm_start is not None:
            x0_mm = warm_start.x
        x0_mm = check_start(x0_mm)
        p = parameter_vector(config, design)
        grid = crank_grid(config.points)
        t_epi = epigraph_start(x0_mm / 1000.0, p, config) if self.uses_epigraph else None
        x, lbx, ubx = bounds_and_start(config, x0_mm, t_epi)
        chosen: list[int] = [0, config.points // 2]  # theta2 = 0 and 180 deg: gamma's extremes
        rows0 = self._grid_rows(x0_mm / 1000.0, p, t_epi, config, grid)
        for g, v in rows0.items():  # the tightest angle of each group at the start
            j = _tightest(g, v)
            if j not in chosen:
                chosen.append(j)
        chosen = chosen[: self.slots]
        t0 = time.perf_counter()
        nit = nfev = 0
        lam = None
        status, converged, rounds = "not_run", False, 0
        while rounds < self.max_rounds:
            rounds += 1
            angles = np.zeros(self.slots)
            mask = np.zeros(self.slots)
            angles[: len(chosen)] = grid[chosen]
            mask[: len(chosen)] = 1.0
            solver = self._cold if lam is None else self._warm
            args = dict(x0=x, p=np.concatenate([p, angles, mask]), lbx=lbx, ubx=ubx,
                        lbg=self._lbg, ubg=self._ubg)
            if lam is not None:
                args.update(lam_g0=lam[0], lam_x0=lam[1])
            try:
                sol = solver(**args)
            except RuntimeError as exc:
                status, converged = f"evaluation_error: {str(exc).splitlines()[0]}", False
                break
            st = solver_stats(solver)
            nit += int(st.get("iter_count", 0))
            nfev += int(st.get("n_call_nlp_f", 0))
            status, converged = st.get("return_status", "unknown"), bool(st.get("success", False))
            if not converged:
                break
            x = np.array(sol["x"]).ravel().tolist()
            lam = (np.array(sol["lam_g"]).ravel(), np.array(sol["lam_x"]).ravel())
            r = np.array(x[:4]) * LENGTH_SCALE_M
            t = x[4] if self.uses_epigraph else None
            full = self._grid_rows(r, p, t, config, grid)
            new = []
            for g, v in full.items():
                bad = violation(g, v)
                if np.nanmax(bad) > EXCHANGE_TOLERANCE or np.any(np.isnan(v)):
                    j = int(np.nanargmax(np.where(np.isnan(v), np.inf, bad)))
                    if j not in chosen and j not in new:
                        new.append(j)
            if not new:
                break
            if len(chosen) + len(new) > self.slots:
                return self._fallback(x0_mm, config, design, seed, t0, nit, nfev, rounds)
            chosen += new
        wall = time.perf_counter() - t0
        lengths_mm = tuple(float(v) * LENGTH_SCALE_M * 1000 for v in x[:4])
        if not converged:
            message = status
            if all(math.isfinite(v) for v in lengths_mm):
                message += "; " + unverified_summary(verify(lengths_mm, config, design), config)
            return DesignResult(solver="ipopt-exchange", objective=config.objective, x=lengths_mm,
                                fun=math.nan, success=False, converged=False, status=status,
                                message=message, nit=nit, nfev=nfev, wall_time_s=wall,
                                x0=tuple(map(float, x0_mm)), seed=seed,
                                extra={"rounds": rounds, "slots_used": len(chosen)})
        exchanged = rounds < self.max_rounds or not new
        check = verify(lengths_mm, config, design)
        # the last round's full-grid rows are those of the answer
        rows = {g: np.atleast_1d(np.asarray(v, dtype=float))
                for g, v in design_rows(r, p, config.fixes_ground).items()}
        rows.update(full)
        active = active_names(rows, ACTIVE_TOLERANCE)
        success = converged and exchanged and check.feasible
        message = status if exchanged else f"{status}; exchange did not settle in {self.max_rounds} rounds"
        if converged and not check.feasible:
            message += (f"; but the fine-grid check failed: {check.worst_group} violated by "
                        f"{check.max_violation:.3g} > {check.tolerance:g}")
        return DesignResult(
            solver="ipopt-exchange", objective=config.objective, x=lengths_mm, fun=check.fun,
            success=success, converged=converged, status=status, message=message, nit=nit,
            nfev=nfev, wall_time_s=wall, x0=tuple(map(float, x0_mm)), seed=seed,
            max_violation=check.max_violation, verify_tolerance=check.tolerance,
            rocker_range_deg=check.rocker_range_deg,
            transmission_angle_extremes_deg=check.transmission_angle_extremes_deg,
            constraints={g: np.asarray(v).tolist() for g, v in rows.items()}, active=active,
            extra={"rounds": rounds, "slots_used": len(chosen),
                   "slot_angles_deg": sorted(float(np.degrees(grid[j])) for j in chosen),
                   "worst_group": check.worst_group})

    def _fallback(self, x0_mm, config, design, seed, t0, nit, nfev, rounds):
        """Slots exhausted: the full NLP, built on first need, honest about it."""
        if self._full is None:
            self._full = IpoptDesignSolver(self.config, self.options)
        res = self._full.solve(x0_mm, config=config, design=design, seed=seed)
        extra = {**res.extra, "rounds": rounds, "fell_back_to_full_nlp": True}
        return replace(res, solver="ipopt-exchange", nit=res.nit + nit, nfev=res.nfev + nfev,
                       wall_time_s=time.perf_counter() - t0, extra=extra,
                       message=res.message + "; exchange slots ran out, solved the full NLP")


def _tightest(group, values) -> int:
    """Index of the row closest to (or furthest past) its bound; rows are normalised so
    that 0 is the limit, feasible above it for lower bounds and below it for upper ones."""
    lo, _ = ROW_BOUNDS[group]
    slack = values if math.isfinite(lo) else -values
    return int(np.argmin(np.where(np.isfinite(slack), slack, -np.inf)))

