"""A custom objective and a custom constraint, without editing the package.

    python examples/custom_objective.py [OUT_DIR]   (default: examples_out/custom_objective)

Custom problem: minimise the peak hand torque (N m) plus 0.001 N m per mm of total link length
(a lighter device), with the coupler r3 at most 220 mm, on top of the usual rows: an 80 deg swing
and transmission angles in 30..150 deg.

Why not in IPOPT: the NLP's objectives and constraint rows are a closed, named set
(formulation/problem.py: OBJECTIVES, ROW_BOUNDS, built symbolically by solvers/ipopt.py), so
``ad.solve`` cannot take a Python callable. What the design offers instead:

* constraints that are bounds go through ProblemConfig as they are (``lower_mm``/``upper_mm``,
  ``ground_mm``, ``rocker_min_mm``, the transmission limits, ``target_range_deg``);
* anything else: the public numpy model (``ad.analyze``, the same equations IPOPT uses) with
  scipy, started from an IPOPT optimum and checked by ``ad.analyze`` on a fine grid, as here;
* a new objective or row for IPOPT itself: add it to formulation/problem.py (a named objective in
  ``smooth_objective``/``epigraph_terms``, a row group in ``per_angle_rows`` and ``ROW_BOUNDS``), a
  change to the package, with its tests.

Writes custom.json into OUT_DIR.
"""
import argparse
import json
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

import ankle_design as ad

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="examples_out/custom_objective", help="output folder")
out = Path(parser.parse_args().out)
out.mkdir(parents=True, exist_ok=True)

POINTS, TARGET_DEG, COUPLER_MAX_MM, WEIGHT_NM_PER_MM = 72, 80.0, 220.0, 1e-3
BAD = 1e3  # objective and constraint value for a linkage that is not a crank-rocker


def cycle(x_mm, points=POINTS):
    try:
        return ad.analyze(ad.Design(lengths=ad.LinkLengths.from_mm(*x_mm)), points=points)
    except ValueError:  # not a crank-rocker
        return None


def objective(x_mm):
    a = cycle(x_mm)
    return BAD if a is None else a.max_hand_torque_nm + WEIGHT_NM_PER_MM * float(np.sum(x_mm))


def inequalities(x_mm):  # each >= 0
    a = cycle(x_mm)
    if a is None:
        return -BAD * np.ones(3)
    g_lo, g_hi = a.transmission_angle_extremes_deg
    return np.array([g_lo - 30.0, 150.0 - g_hi, COUPLER_MAX_MM - x_mm[2]])


def swing(x_mm):  # = 0
    a = cycle(x_mm)
    return -BAD if a is None else a.rocker_range_deg - TARGET_DEG


start = ad.solve(ad.Problem(objective="torque", points=POINTS, ground_mm=280.0), starts=2)
print(f"IPOPT torque optimum (start): {np.round(start.x, 2)} mm, r3 = {start.x[2]:.1f} mm")
res = minimize(objective, np.array(start.x), method="SLSQP", bounds=[(100.0, 300.0)] * 4,
               constraints=[{"type": "ineq", "fun": inequalities}, {"type": "eq", "fun": swing}],
               options={"maxiter": 200, "ftol": 1e-10})
fine = cycle(res.x, points=3600)  # the check on a fine grid, as the package verifies its optima
g_lo, g_hi = fine.transmission_angle_extremes_deg
ok = bool(res.success and abs(fine.rocker_range_deg - TARGET_DEG) < 1e-3 and g_lo >= 30 - 1e-3
          and g_hi <= 150 + 1e-3 and res.x[2] <= COUPLER_MAX_MM + 1e-6)
report = {"success": ok, "message": res.message, "lengths_mm": res.x.tolist(), "objective": float(res.fun),
          "hand_torque_nm": fine.max_hand_torque_nm, "rocker_range_deg": fine.rocker_range_deg,
          "transmission_angle_extremes_deg": [g_lo, g_hi], "nfev": int(res.nfev)}
(out / "custom.json").write_text(json.dumps(report, indent=2) + "\n")
print(f"custom optimum: {np.round(res.x, 2)} mm, hand torque {fine.max_hand_torque_nm:.4f} N m, swing "
      f"{fine.rocker_range_deg:.4f} deg, gamma {g_lo:.2f}..{g_hi:.2f} deg ({res.nfev} evaluations)")
print(f"wrote {out / 'custom.json'}")
if not ok:
    raise SystemExit(f"the custom problem did not end verified: {res.message}")
