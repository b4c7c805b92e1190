"""`ankle-design optimize`: one optimal design by IPOPT (the NLP) or differential evolution.

Exit codes: 0 a verified optimum, 1 the solver ran but did not return a verified feasible
design (the JSON still says why), 2 bad options.
"""
from __future__ import annotations

import argparse
import json

from formulation.design import Design, ExternalLoad
from formulation.problem import OBJECTIVES, ProblemConfig

SOLVERS = ("ipopt", "de")
PAPER_READINGS = ("printed", "intended")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    c, d = ProblemConfig(), ExternalLoad()
    parser.add_argument("--solver", choices=SOLVERS, default="ipopt", help="(default: %(default)s)")
    parser.add_argument("--objective", choices=OBJECTIVES, default=c.objective,
                        help="paper: |min theta4| (eq 30); transmission: max|gamma - 90 deg|; "
                        "torque: peak input torque; compact: sum of lengths (default: %(default)s)")
    parser.add_argument("--target-range-deg", type=float, default=c.target_range_deg,
                        help="rocker swing, degrees (default: %(default)s)")
    parser.add_argument("--points", type=int, default=c.points,
                        help="crank-grid points of the NLP (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the start generator / DE (default: %(default)s)")
    parser.add_argument("--bounds-mm", type=float, nargs=2, default=[c.lower_mm, c.upper_mm],
                        metavar=("LO", "HI"), help="link-length box, mm (default: %(default)s)")
    parser.add_argument("--transmission-deg", type=float, nargs=2,
                        default=[c.transmission_min_deg, c.transmission_max_deg],
                        metavar=("MIN", "MAX"), help="transmission-angle limits, deg (default: %(default)s)")
    parser.add_argument("--singularity-min", type=float, default=c.singularity_min,
                        help="lower limit of the singularity margin (default: %(default)s)")
    parser.add_argument("--ground-mm", type=float, default=None,
                        help="fix the ground link r1, mm, which fixes the scale (default: free)")
    parser.add_argument("--load", type=float, default=d.force_n, metavar="N",
                        help="external load F_E, N (default: %(default).2f)")
    parser.add_argument("--load-arm", type=float, default=1000 * d.arm_m, metavar="MM",
                        help="arm r_E of F_E from O4, mm (default: %(default)s)")
    parser.add_argument("--paper-reading", choices=PAPER_READINGS, default=None,
                        help="with --solver de --objective paper: the paper's pseudo-objective "
                        "(eqs 24-31) as printed or in its intended reading (default: our constraints)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def config_from_args(args) -> tuple[ProblemConfig, Design]:
    config = ProblemConfig(
        objective=args.objective, points=args.points, lower_mm=args.bounds_mm[0],
        upper_mm=args.bounds_mm[1], target_range_deg=args.target_range_deg,
        transmission_min_deg=args.transmission_deg[0], transmission_max_deg=args.transmission_deg[1],
        singularity_min=args.singularity_min, ground_mm=args.ground_mm)
    design = Design(load=ExternalLoad(force_n=args.load, arm_m=args.load_arm / 1000.0))
    return config, design


def solve(args):
    """The DesignResult for the parsed options."""
    config, design = config_from_args(args)
    if args.paper_reading is not None and (args.solver != "de" or args.objective != "paper"):
        raise ValueError(f"--paper-reading = {args.paper_reading!r}: only with --solver de --objective paper")
    if args.solver == "ipopt":
        from solvers.ipopt import IpoptDesignSolver
        from solvers.multistart import best_of_starts

        return best_of_starts(IpoptDesignSolver(config), config, design, seed=args.seed)
    from solvers import de

    if args.paper_reading is not None:
        return de.solve_paper_de(reading=args.paper_reading, config=config, design=design, seed=args.seed)
    return de.solve_de(config, design, seed=args.seed)


def run(args) -> int:
    result = solve(args)
    if args.json:
        d = result.to_dict()
        d.pop("extra", None)
        print(json.dumps(d))
    else:
        r1, r2, r3, r4 = result.lengths_mm
        verdict = "success" if result.success else "FAILURE"
        print(f"{verdict}: {result.solver} / {result.objective}: {result.message}")
        print(f"lengths r1..r4        {r1:.3f} / {r2:.3f} / {r3:.3f} / {r4:.3f} mm")
        print(f"objective             {result.fun:.6g}")
        print(f"rocker range          {result.rocker_range_deg:.6f} deg (closed form)")
        lo, hi = result.transmission_angle_extremes_deg
        print(f"transmission angle    {lo:.4f} .. {hi:.4f} deg")
        print(f"max violation         {result.max_violation:.3g} (fine grid, tolerance {result.verify_tolerance:g})")
        print(f"iterations / f-evals  {result.nit} / {result.nfev}; wall time {result.wall_time_s:.3f} s")
        if result.active:
            shown = ", ".join(result.active[:8]) + (" ..." if len(result.active) > 8 else "")
            print(f"active constraints    {shown}")
    return 0 if result.success else 1
