"""One device for a cohort: a multi-setting NLP with common r1, r3, r4 and K crank lengths.

The device has one ground, coupler and rocker and K holes in the crank, r2_1..r2_K, one
per swing setting (e.g. 40, 60, 80 deg for progressive therapy). Setting k is the linkage
(r1, r2_k, r3, r4). The NLP is built once from the same rows as the single-design NLP of
:mod:`solvers.ipopt`: the per-angle rows of :func:`formulation.problem.per_angle_rows` over
the grid, :func:`formulation.problem.design_rows` (each setting's rocker-range equality,
Grashof and ground rows) and :func:`formulation.multi_setting.hand_torque_rows` (|T| * chain ratio
<= capacity at every grid angle), once per setting. By default they are the small pieces of
:mod:`solvers.grid_nlp` (compiled, with their maps over the grid) at setting k's variables
x_k = S_k x, so the Jacobian is J_k S_k and the Hessian S_k' H_k S_k (``derivatives=
"structured"``); ``"autodiff"`` builds one SX graph of every setting and angle and lets CasADi
differentiate it (the reference the tests compare the structured build against). Each
setting carries its own parameter vector: the common one with the setting's target swing.

Variables (scaled by ``LENGTH_SCALE_M`` like the single NLP): x = (r1, r3, r4, r2_1..r2_K)
and, for the min-max objectives, one epigraph t common to all settings.

Objectives (``ProblemConfig.objective``):

* ``torque``: max over settings and grid angles of |T_k| / (F_E r_E): the smallest peak crank
  (so hand) torque of the worst setting, at the given (worst-case) load;
* ``compact``: (r1 + r3 + r4 + mean_k r2_k) / scale, the mean over settings of the single
  NLP's compact objective (with K = 1 it is r1 + r2 + r3 + r4);
* ``transmission``: max over settings of |gamma - 90 deg|.

Parameters: the common vector of :data:`formulation.problem.PARAMETERS` (load, section,
limits), the K target swings and the K crank-torque limits (capacity / ratio), so a new
cohort (load, capacities, swings) re-solves the same ``nlpsol``.

Every result is checked per setting on the 0.01 deg grid (:func:`solvers.verify.verify` with
the setting's target swing) plus the hand torque on the same grid; ``success`` only when
IPOPT converged and every setting verified.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from formulation.multi_setting import hand_torque_rows
from formulation.cycle import crank_grid
from formulation.design import Design
from formulation.kinematics import rocker_range
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.problem import (EPIGRAPH_OBJECTIVES, LENGTH_SCALE_M, PARAMETERS, ROW_BOUNDS, ProblemConfig,
                                 design_rows, model_at, parameter_vector, smooth_objective, to_reporting_unit,
                                 violation)

from .compiled import Evaluation
from .grid_nlp import mapped_hess_sum, mapped_over
from .ipopt import per_angle_function, symbols
from .nlpsol import epigraph_start, solver_stats
from .options import DEFAULT_IPOPT_OPTIONS
from .starts import crank_rocker_starts
from .multi_setting_result import DeviceSetting, MultiSettingResult
from .verify import VERIFY_TOLERANCE, fine_grid, verify
from .multi_setting_pieces import check_targets, hand_pieces, per_setting


MAX_SETTINGS = 6
COHORT_OBJECTIVES = ("torque", "compact", "transmission")
DERIVATIVES = ("structured", "autodiff")
HAND_GROUPS = ("hand_torque_pos", "hand_torque_neg")
_NP = len(PARAMETERS)
_TARGET = PARAMETERS.index("target_range_rad")


class MultiSettingSolver:
    """Build the K-setting NLP once for ``config``'s structure and K; :meth:`solve` re-solves it.

    ``config`` gives the objective, grid, bounds, limits and the rocker floor; its
    ``target_range_deg`` is not used (the K targets are parameters of :meth:`solve`).
    """

    builds = 0

    def __init__(self, config: ProblemConfig, settings: int, ipopt_options: dict | None = None,
                 derivatives: str = "structured", compile: bool = True):
        """``derivatives``: "structured" (the single NLP's per-angle pieces and their maps,
        compiled when ``compile`` and a C compiler allow, as in :mod:`solvers.grid_nlp`,
        assembled per setting) or "autodiff" (CasADi's AD of one SX graph of every setting
        and angle: the reference the structured derivatives are tested against; slow to build)."""
        if derivatives not in DERIVATIVES:
            raise ValueError(f"derivatives = {derivatives!r}: expected one of {DERIVATIVES}")
        self.derivatives, self.compile = derivatives, bool(compile)
        if config.objective not in COHORT_OBJECTIVES:
            raise ValueError(f"objective = {config.objective!r}: expected one of {COHORT_OBJECTIVES}")
        if isinstance(settings, bool) or not isinstance(settings, (int, np.integer)) or not 1 <= settings <= MAX_SETTINGS:
            raise ValueError(f"settings = {settings!r}: expected a whole number in 1..{MAX_SETTINGS}")
        self.config, self.k = config, int(settings)
        # a start off some setting's crank-rocker region meets NaN rows: IPOPT steps back, and
        # a solve that cannot recover says so in its result; CasADi's NaN warnings, and the
        # parameter multipliers (which nothing here reads, and which NaN there breaks), are
        # left out of the output
        self.options = {**DEFAULT_IPOPT_OPTIONS, "show_eval_warnings": False, "calc_lam_p": False,
                        **(ipopt_options or {})}
        t0 = time.perf_counter()
        self._build()
        self.build_time_s = time.perf_counter() - t0
        type(self).builds += 1

    @property
    def uses_epigraph(self) -> bool:
        return self.config.objective in EPIGRAPH_OBJECTIVES

    def _setting_index(self, k: int) -> list[int]:
        """Where setting k's variables (r1, r2_k, r3, r4[, t]) sit in x."""
        return [0, 3 + k, 1, 2] + ([3 + self.k] if self.uses_epigraph else [])

    def setting_x(self, x, k: int):
        """The single NLP's variables (r1, r2_k, r3, r4[, t]) of setting k."""
        return ca.vertcat(*(x[i] for i in self._setting_index(k)))

    def _selection(self, k: int) -> ca.DM:
        """The 0/1 matrix that takes x to setting k's variables (:meth:`setting_x`)."""
        index = self._setting_index(k)
        sel = np.zeros((len(index), 3 + self.k + (1 if self.uses_epigraph else 0)))
        sel[np.arange(len(index)), index] = 1.0
        return ca.DM(sel)

    def _build(self):
        if self.derivatives == "autodiff":
            self._build_autodiff()
        else:
            self._build_structured()

    def _build_structured(self):
        """The same rows, objective and order as :meth:`_build_autodiff`, from small pieces:
        setting k's rows are the single NLP's per-angle and design pieces at x_k = S_k x, so
        their Jacobian is J_k S_k and their Hessian S_k' H_k S_k."""
        from .compiled import compile_pieces, prepared_pieces  # solvers.compiled imports oracle only

        c, K, n = self.config, self.k, self.config.points
        built, fns, self.evaluation = prepared_pieces(c, self.compile)
        hand = hand_pieces(c, n)
        if self.evaluation.mode == "compiled":
            hand, _ = compile_pieces(hand)
        nd = sum(count for _, count in built["design_groups"])
        m, mh = built["m"], len(HAND_GROUPS)
        # one setting's rows, in the NLP's order: (group, number of rows)
        layout = list(built["design_groups"]) + [(gr, n) for gr in (*built["angle_groups"], *HAND_GROUPS)]
        per_setting = sum(count for _, count in layout)
        x = ca.MX.sym("x", 3 + K + (1 if self.uses_epigraph else 0))
        p = ca.MX.sym("p", _NP + 2 * K)  # common parameters, K targets (rad), K crank-torque limits (N m)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", K * per_setting)
        grid = ca.DM(crank_grid(n)).T
        angle, angle_jac = mapped_over(fns, "angle", n), mapped_over(fns, "angle_jac", n)
        angle_hess = mapped_hess_sum(fns, n)
        g, jac, f, grad, hess, hess_f = [], [], 0, 0, 0, 0
        lb, ub, self.slices = [], [], []
        for k in range(K):
            sel, pk, limit = self._selection(k), self._setting_p(p, k), p[_NP + K + k]
            xk = ca.mtimes(sel, x)
            lam = lam_g[k * per_setting:(k + 1) * per_setting]
            lam_angle = ca.reshape(lam[nd:nd + m * n], n, m).T
            lam_hand = ca.reshape(lam[nd + m * n:], n, mh).T
            rows, blocks = angle(xk, pk, grid), angle_jac(xk, pk, grid)
            hrows, hblocks = hand[f"hand_over_{n}"](xk, pk, grid, limit), hand[f"hand_jac_over_{n}"](xk, pk, grid, limit)
            g += [fns["design"](xk, pk), ca.reshape(rows.T, m * n, 1), ca.reshape(hrows.T, mh * n, 1)]
            nx1 = sel.shape[0]
            jac += [ca.mtimes(fns["design_jac"](xk, pk), sel),
                    ca.mtimes(ca.reshape(blocks.T, m * n, nx1), sel),
                    ca.mtimes(ca.reshape(hblocks.T, mh * n, nx1), sel)]
            hk = (fns["design_hess"](xk, pk, lam[:nd]) + angle_hess(xk, pk, grid, lam_angle)
                  + hand[f"hand_hess_sum_{n}"](xk, pk, grid, limit, lam_hand))
            hess = hess + ca.mtimes([sel.T, hk, sel])
            # the mean of the single NLP's objective over settings (with a common t: t itself)
            f = f + fns["objective"](xk, pk) / K
            grad = grad + ca.mtimes(sel.T, fns["objective_grad"](xk, pk)) / K
            hess_f = hess_f + ca.mtimes([sel.T, fns["objective_hess"](xk, pk), sel]) / K
            offset, sl = k * per_setting, {}
            for group, count in layout:
                lo, hi = ROW_BOUNDS[group]
                lb.extend([lo] * count)
                ub.extend([hi] * count)
                sl[group] = slice(offset, offset + count)
                offset += count
            self.slices.append(sl)
        self.lbg, self.ubg = np.array(lb), np.array(ub)
        g, jac = ca.vertcat(*g), ca.vertcat(*jac)
        hess = lam_f * hess_f + hess
        xp, lxp = ["x", "p"], ["x", "p", "lam_f", "lam_g"]
        self.functions = {
            "grad_f": ca.Function("nlp_grad_f", [x, p], [f, grad], xp, ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g, jac], xp, ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(hess)], lxp,
                                    ["triu_hess_gamma_x_x"]),
        }
        self._solver = ca.nlpsol("ankle_cohort", "ipopt", {"x": x, "p": p, "f": f, "g": g},
                                 {**self.options, **self.functions})

    def _build_autodiff(self):
        c, K, n = self.config, self.k, self.config.points
        self.evaluation = Evaluation("interpreted", reason="derivatives='autodiff'")
        x = ca.SX.sym("x", 3 + K + (1 if self.uses_epigraph else 0))
        p = ca.SX.sym("p", _NP + 2 * K)  # common parameters, K targets (rad), K crank-torque limits (N m)
        xs, ps = symbols(c)
        per_angle, angle_groups = per_angle_function(c, xs, ps)
        theta, limit = ca.SX.sym("theta2"), ca.SX.sym("crank_limit_nm")
        hrows = hand_torque_rows([xs[i] * LENGTH_SCALE_M for i in range(4)], ps, theta, limit)
        hand = ca.Function("hand_torque", [xs, ps, theta, limit], [ca.vertcat(*hrows.values())],
                           ["x", "p", "theta2", "crank_limit_nm"], ["rows"])
        grid = ca.DM(crank_grid(n)).T
        angle_map, hand_map = per_angle.map(n), hand.map(n)
        parts, lb, ub, self.slices = [], [], [], []
        offset = 0
        f = 0
        for k in range(K):
            pk = self._setting_p(p, k)
            xk = self.setting_x(x, k)
            rk = [xk[i] * LENGTH_SCALE_M for i in range(4)]
            groups = {}
            for group, value in design_rows(rk, pk, c).items():
                groups[group] = value if isinstance(value, list) else [value]
            mapped = angle_map(xk, pk, grid)
            for i, group in enumerate(angle_groups):
                groups[group] = [mapped[i, j] for j in range(n)]
            hm = hand_map(xk, pk, grid, p[_NP + K + k])
            for i, group in enumerate(hrows):
                groups[group] = [hm[i, j] for j in range(n)]
            sl = {}
            for group, rows in groups.items():
                parts.extend(rows)
                lo, hi = ROW_BOUNDS[group]
                lb.extend([lo] * len(rows))
                ub.extend([hi] * len(rows))
                sl[group] = slice(offset, offset + len(rows))
                offset += len(rows)
            self.slices.append(sl)
            # the mean of the single NLP's objective over settings; with the common epigraph t
            # (torque, transmission) every term is t itself
            f = f + smooth_objective(rk, pk, c.objective, xk[4] if self.uses_epigraph else None) / K
        self.lbg, self.ubg = np.array(lb), np.array(ub)
        self._nlp = {"x": x, "p": p, "f": f, "g": ca.vertcat(*parts)}  # the reference graph (tests)
        self._solver = ca.nlpsol("ankle_cohort", "ipopt", self._nlp, self.options)

    # --- parameters, bounds, starts ---------------------------------------------------------

    def setting_configs(self, targets_deg) -> list[ProblemConfig]:
        return [replace(self.config, target_range_deg=float(t)) for t in check_targets(targets_deg, self.k)]

    def parameters(self, targets_deg, design: Design, hand_capacity_nm) -> np.ndarray:
        targets = check_targets(targets_deg, self.k)
        capacity = per_setting(hand_capacity_nm, self.k, "hand_capacity_nm")
        base = parameter_vector(self.config, design)
        return np.concatenate([base, np.radians(targets), capacity / design.drive.ratio])

    @staticmethod
    def _setting_p(p, k: int):
        """Setting k's parameter vector from the cohort's ``p`` (numpy, or CasADi in the
        builds): the common parameters with setting k's target swing in its place."""
        return p[list(range(_TARGET)) + [_NP + k] + list(range(_TARGET + 1, _NP))]

    def bounds(self):
        c = self.config
        lo, hi = c.lower_mm / 1000 / LENGTH_SCALE_M, c.upper_mm / 1000 / LENGTH_SCALE_M
        lbx, ubx = [lo] * (3 + self.k), [hi] * (3 + self.k)
        if c.rocker_min_mm is not None:
            lbx[2] = max(lo, c.rocker_min_mm / 1000 / LENGTH_SCALE_M)
        if self.uses_epigraph:
            lbx.append(0.0)
            ubx.append(math.inf)
        return lbx, ubx

    def starts(self, targets_deg, n: int, seed: int = 0) -> np.ndarray:
        """``n`` starts (r1, r3, r4, r2_1..r2_K) mm: the paper's design, then crank-rocker Sobol
        points (solvers.starts); each crank scaled from the start's own swing s0 to the
        setting's, r2_k = r2 sin(s_k / 2) / sin(s0 / 2) (the swing of a short crank against a
        long ground), kept a crank-rocker and inside the box."""
        c = self.config
        targets = np.radians(check_targets(targets_deg, self.k))
        four = np.vstack([np.clip(PAPER_LENGTHS_MM, c.lower_mm, c.upper_mm),
                          crank_rocker_starts(max(n - 1, 1), c, seed=seed)])[:n]
        out = []
        for r1, r2, r3, r4 in four:
            if c.rocker_min_mm is not None:
                r4 = max(r4, c.rocker_min_mm)
            s0 = float(rocker_range(r1, r2, r3, r4))
            s0 = s0 if math.isfinite(s0) and s0 > 0 else math.radians(60.0)
            cranks = r2 * np.sin(targets / 2) / math.sin(s0 / 2)
            longest_other = min(r1, r3, r4) - c.grashof_margin_mm - 1.0
            cranks = np.clip(cranks, c.lower_mm, max(c.lower_mm, min(c.upper_mm, longest_other)))
            out.append([r1, r3, r4, *cranks])
        return np.array(out)

    # --- solve --------------------------------------------------------------------------------

    def solve(self, x0_mm, targets_deg, design: Design, hand_capacity_nm, seed: int | None = None) -> MultiSettingResult:
        """Solve from ``x0_mm`` = (r1, r3, r4, r2_1..r2_K) mm. Never raises for a failed
        solve: the result says so."""
        c, K = self.config, self.k
        x0_mm = np.asarray(x0_mm, dtype=float)
        if x0_mm.shape != (3 + K,) or not np.all(np.isfinite(x0_mm)):
            raise ValueError(f"x0_mm = {x0_mm.tolist()}: expected {3 + K} finite lengths in mm (r1, r3, r4, r2_1..)")
        p = self.parameters(targets_deg, design, hand_capacity_nm)
        capacity = per_setting(hand_capacity_nm, K, "hand_capacity_nm")
        configs = self.setting_configs(targets_deg)
        x0 = list(x0_mm / 1000.0 / LENGTH_SCALE_M)
        if self.uses_epigraph:
            x0.append(max(epigraph_start(self._lengths_m(x0_mm, k), self._setting_p(p, k), configs[k])
                          for k in range(K)))
        lbx, ubx = self.bounds()
        t0 = time.perf_counter()
        try:
            sol, failure = self._solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg), None
        except RuntimeError as exc:
            sol, failure = None, str(exc).splitlines()[0]
        wall = time.perf_counter() - t0
        stats = solver_stats(self._solver)
        status = stats.get("return_status", "evaluation_error" if sol is None else "unknown")
        common = dict(solver="ipopt-cohort", objective=c.objective, nit=int(stats.get("iter_count", 0)),
                      nfev=int(stats.get("n_call_nlp_f", 0)), wall_time_s=wall,
                      x0=tuple(float(v) for v in x0_mm), seed=seed, verify_tolerance=VERIFY_TOLERANCE)
        if sol is None:
            return MultiSettingResult(x=tuple(float(v) for v in x0_mm), fun=math.nan, success=False, converged=False,
                                status=status, message=failure, **common)
        xopt = np.array(sol["x"]).ravel()
        x_mm = xopt[:3 + K] * LENGTH_SCALE_M * 1000.0
        g = np.array(sol["g"]).ravel()
        settings = tuple(self._check(x_mm, k, configs[k], design, capacity[k], g) for k in range(K))
        converged = bool(stats.get("success", False))
        verified = all(s.verified for s in settings)
        message = status
        bad = [f"setting {s.target_range_deg:g} deg: {s.worst_group} violated by {s.max_violation:.3g}"
               for s in settings if not s.verified]
        if bad:
            message += "; fine-grid check failed: " + "; ".join(bad)
        return MultiSettingResult(x=tuple(float(v) for v in x_mm), fun=self._fun(x_mm, p, configs, settings),
                            success=converged and verified, converged=converged, status=status, message=message,
                            settings=settings,
                            extra={"x_opt": xopt.tolist(), "solver_fun": float(sol["f"]),
                                   "solver_objective": (to_reporting_unit(c.objective, float(sol["f"]), p[:_NP])
                                                        if self.uses_epigraph else float(sol["f"]))},
                            **common)

    def _lengths_m(self, x_mm, k: int) -> np.ndarray:
        return np.array([x_mm[0], x_mm[3 + k], x_mm[1], x_mm[2]]) / 1000.0

    def _check(self, x_mm, k, config, design: Design, capacity_nm, g) -> DeviceSetting:
        r_m = self._lengths_m(x_mm, k)
        lengths_mm = tuple(float(v) for v in 1000.0 * r_m)
        check = verify(lengths_mm, config, design)
        worst, worst_group = check.max_violation, check.worst_group
        peak_crank = peak_hand = math.nan
        if math.isfinite(worst):
            p = parameter_vector(config, design)
            torque = model_at(r_m, p, fine_grid())["torque"]
            peak_crank = float(np.max(np.abs(torque)))
            peak_hand = peak_crank * design.drive.ratio
            limit = capacity_nm / design.drive.ratio
            over = max(float(np.max(violation("hand_torque_pos", (limit - torque) / limit))),
                       float(np.max(violation("hand_torque_neg", (limit + torque) / limit))))
            if over > worst:
                worst, worst_group = over, "hand_torque"
        return DeviceSetting(
            target_range_deg=config.target_range_deg, crank_mm=lengths_mm[1], lengths_mm=lengths_mm,
            rocker_range_deg=check.rocker_range_deg,
            transmission_angle_extremes_deg=check.transmission_angle_extremes_deg,
            max_input_torque_nm=peak_crank, max_hand_torque_nm=peak_hand, hand_capacity_nm=float(capacity_nm),
            max_violation=float(worst), worst_group=worst_group, verified=bool(worst <= check.tolerance),
            constraints={grp: g[s].tolist() for grp, s in self.slices[k].items()})

    def _fun(self, x_mm, p, configs, settings) -> float:
        obj = self.config.objective
        if obj == "torque":
            return max(s.max_input_torque_nm for s in settings)
        if obj == "compact":
            return float(x_mm[0] + x_mm[1] + x_mm[2] + np.mean(x_mm[3:]))
        ex = [s.transmission_angle_extremes_deg for s in settings]
        return max(max(90.0 - lo, hi - 90.0) for lo, hi in ex)

    def solve_multistart(self, targets_deg, design: Design, hand_capacity_nm, n_starts: int = 4,
                         seed: int = 0) -> MultiSettingResult:
        """The best verified result over ``n_starts`` starts (:meth:`starts`); when none
        verified, the one with the smallest fine-grid violation."""
        results = [self.solve(x0, targets_deg, design, hand_capacity_nm, seed=seed)
                   for x0 in self.starts(targets_deg, n_starts, seed)]
        ok = [r for r in results if r.success]
        best = (min(ok, key=lambda r: r.fun) if ok else
                min(results, key=lambda r: r.max_violation if math.isfinite(r.max_violation) else math.inf))
        extra = {**best.extra, "starts": len(results), "successful_starts": len(ok),
                 "start_funs": [r.fun if r.success else None for r in results]}
        return replace(best, extra=extra, wall_time_s=sum(r.wall_time_s for r in results),
                       nfev=sum(r.nfev for r in results))
