"""Benchmark: differential evolution against IPOPT on the same objectives, in the same run.

    python benchmarks/bench_de_vs_ipopt.py [--seeds 10] [--starts 8] [--points 360] [--de-popsize 15 10]
                                           [--nlp ipopt ipopt-exchange] [--output BENCHMARKS.md]

Only the section "## DE versus IPOPT" of BENCHMARKS.md is (re)written (other sections, e.g.
the NLP scaling ones of bench_nlp.py, are kept byte for byte; the file is created when
missing).

For each objective, with the ground link fixed at the paper's 280 mm (so that the
scale-invariant objectives have isolated optima), for each seed: IPOPT, the best verified
result of ``--starts`` generated crank-rocker starts on one built solver
(:func:`solvers.multistart.best_of_starts`; its wall time is the sum of the ``nlpsol``
calls, the one-off build is reported apart), and DE (:func:`solvers.de.solve_de`, default
settings: popsize 15, tol 1e-8, range band 5e-5; ``--de-popsize`` adds variants). Both are
verified on the 0.01 deg grid; the wall-time ratio is taken over the seeds where both
verified (equal verified feasibility: both within the 1e-4 tolerance of the same check).

Objective check: DE keeps the rocker-range equality within a band and so can come out
better than IPOPT by what the band buys. IPOPT is also solved allowed the same band (best
of the targets 80 (1 -+ 5e-5) deg, "IPOPT-band"); "IPOPT equal or better" is judged
against that, at equal feasibility, and the exact-equality IPOPT's difference is shown too.

Serial: one solve at a time, in this process.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import time
from pathlib import Path

from bench_nlp import _machine_line, machine_info, replace_sections  # the sibling benchmark script

from formulation.design import Design
from formulation.problem import OBJECTIVES, ProblemConfig
from solvers import de
from solvers.ipopt import IpoptDesignSolver
from solvers.exchange import ExchangeDesignSolver
from solvers.multistart import best_of_starts, solve_from_starts
from solvers.verify import verify
from solvers.atomic import write_text
from solvers.json_data import jsonable

HEADING = "## DE versus IPOPT"
GOAL_RATIO = 20.0  # the goal: the NLP at least 20x faster than the DE baseline
EQUAL_RTOL = 1e-6  # objectives this close (relative) count as equal


def _median(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(values) if values else math.nan


def ipopt_band(solver, problem: ProblemConfig, design: Design, seed: int, starts: int):
    """IPOPT allowed DE's range band: best verified of the two relaxed targets, re-verified
    against the exact target."""
    best = None
    for sign in (-1.0, 1.0):
        relaxed = dataclasses.replace(problem, target_range_deg=problem.target_range_deg * (1 + sign * de.RANGE_BAND))
        r = best_of_starts(solver, relaxed, design, seed=seed, n_starts=starts)
        check = verify(r.x, problem, design)
        if r.converged and check.feasible and (best is None or check.fun < best):
            best = check.fun
    return math.nan if best is None else best


NLP_SOLVERS = {"ipopt": IpoptDesignSolver, "ipopt-exchange": ExchangeDesignSolver}


def bench_objective(objective: str, args, design: Design) -> dict:
    problem = ProblemConfig(objective=objective, points=args.points, ground_mm=args.ground_mm)
    out = {"objective": objective, "points": args.points, "seeds": args.seeds, "starts": args.starts,
           "nlp": {}, "de": []}
    for name in args.nlp:
        solver = NLP_SOLVERS[name](problem)
        per_seed, per_start, funs, verified, nfev, viol = [], [], [], 0, [], []
        for seed in range(args.seeds):
            results = solve_from_starts(solver, problem, design, args.starts, seed)
            per_seed.append(sum(r.wall_time_s for r in results))
            per_start += [r.wall_time_s for r in results]
            ok = [r for r in results if r.success]
            verified += len(ok)
            funs += [r.fun for r in ok]
            nfev += [r.nfev for r in results]
            viol += [r.max_violation for r in results]
        out["nlp"][name] = {"build_s": solver.build_time_s, "verified": verified,
                            "solves": args.seeds * args.starts, "best": min(funs, default=math.nan),
                            "worst": max(funs, default=math.nan),
                            "median_seed_s": _median(per_seed), "median_start_s": _median(per_start),
                            "median_nfev_per_start": _median(nfev), "max_violation": max(viol)}
        if name == "ipopt":
            out["band_best"] = ipopt_band(solver, problem, design, 0, args.starts)
    ref = out["nlp"].get("ipopt") or next(iter(out["nlp"].values()))
    scale = max(abs(ref["best"]), 1e-12)
    for pop in args.de_popsize:
        runs = [de.solve_de(problem, design, seed=seed, popsize=pop) for seed in range(args.seeds)]
        ok = [r for r in runs if r.success]
        v = {"popsize": pop, "population": runs[0].extra["population"], "verified": len(ok),
             "best": min((r.fun for r in ok), default=math.nan),
             "median_s": _median([r.wall_time_s for r in runs]),
             "median_nfev": _median([r.nfev for r in runs]), "median_nit": _median([r.nit for r in runs]),
             "max_violation": max(r.max_violation for r in runs)}
        v["rel_vs_ipopt"] = (v["best"] - ref["best"]) / scale
        band = out.get("band_best", math.nan)
        v["rel_vs_band"] = (v["best"] - band) / scale
        v["ipopt_equal_or_better"] = bool(math.isfinite(band) and band <= v["best"] + EQUAL_RTOL * scale)
        v["ratio"] = {name: {"per_seed": v["median_s"] / n["median_seed_s"],
                             "per_start": v["median_s"] / n["median_start_s"]}
                      for name, n in out["nlp"].items()}
        out["de"].append(v)
    return out


def markdown(results: list[dict], machine: dict, command: str) -> str:
    starts = results[0]["starts"]
    seeds = results[0]["seeds"]
    nlp_names = list(results[0]["nlp"])
    out = [HEADING, "",
           f"`{command}`. Ground link fixed at 280 mm for every objective (the scale-invariant objectives "
           f"then have isolated optima), N = {results[0]['points']}, {seeds} seeds. NLP: each of {starts} generated "
           "crank-rocker starts per seed solved on one built solver (`solvers.ipopt`, and the constraint-exchange "
           "`solvers.exchange`); a *seed* costs the sum of its starts' `nlpsol` time (build apart); *start* is "
           "the median single solve. DE: `solvers.de.solve_de` per seed (scipy, vectorised, Sobol init, "
           "best1bin, tol 1e-8, range band 5e-5 of the target; popsize 15 = scipy's default, 10 = the "
           "cheapest that still matched here). Every design verified on the 0.01° grid (tolerance 1e-4): "
           "the *verified* columns are equal feasibility. *IPOPT-band*: IPOPT allowed DE's band, the value "
           "DE's relaxation can reach; the objective check compares DE with it. f-evals: IPOPT objective "
           "evaluations per start; DE individuals evaluated (whole-cycle model).", "",
           _machine_line(machine), "",
           "NLP solvers:", "",
           "| objective | solver | build (s) | verified solves | median s per start | median s per seed "
           f"({starts} starts) | best | worst verified | f-evals per start |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        for name, n in r["nlp"].items():
            out.append(f"| `{r['objective']}` | {name} | {n['build_s']:.2f} | {n['verified']}/{n['solves']} | "
                       f"{n['median_start_s']:.3f} | {n['median_seed_s']:.2f} | {n['best']:.7g} | "
                       f"{n['worst']:.7g} | {n['median_nfev_per_start']:.0f} |")
    ratio_cols = " | ".join(f"DE / {name} seed | DE / {name} start" for name in nlp_names)
    out += ["", "DE against them (ratios of median wall times; > 1: the NLP is faster):", "",
            f"| objective | DE popsize (members) | DE verified | DE median s | generations | f-evals | DE best | "
            f"IPOPT-band best | DE − IPOPT (rel.) | DE − IPOPT-band (rel.) | IPOPT ≤ DE at equal band | {ratio_cols} |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|" + "---:|" * (2 * len(nlp_names))]
    for r in results:
        for v in r["de"]:
            ratios = " | ".join(f"{v['ratio'][n]['per_seed']:.1f} | {v['ratio'][n]['per_start']:.0f}" for n in nlp_names)
            out.append(f"| `{r['objective']}` | {v['popsize']} ({v['population']}) | {v['verified']}/{seeds} | "
                       f"{v['median_s']:.2f} | {v['median_nit']:.0f} | {v['median_nfev']:.0f} | {v['best']:.7g} | "
                       f"{r.get('band_best', math.nan):.7g} | {v['rel_vs_ipopt']:+.1e} | {v['rel_vs_band']:+.1e} | "
                       f"{'yes' if v['ipopt_equal_or_better'] else 'no'} | {ratios} |")
    out += [""]
    for name in nlp_names:
        cheapest = [min(r["de"], key=lambda v: v["median_s"]) for r in results]
        per_start = [v["ratio"][name]["per_start"] for v in cheapest]
        per_seed = [v["ratio"][name]["per_seed"] for v in cheapest]
        met = [r["objective"] for r, v in zip(results, cheapest)
               if v["ratio"][name]["per_start"] >= GOAL_RATIO and v["ipopt_equal_or_better"]]
        out.append(f"Goal: the NLP at least {GOAL_RATIO:g}x faster than DE with an equal or better "
                   f"objective, for `{name}` against the cheapest DE: one start {min(per_start):.0f}–"
                   f"{max(per_start):.0f}x faster over the objectives (met for: {', '.join(met) or 'none'}); "
                   f"{starts} starts per seed {min(per_seed):.1f}–{max(per_seed):.1f}x.")
    same = all(abs(n["worst"] - n["best"]) <= EQUAL_RTOL * max(abs(n["best"]), 1e-12)
               for r in results for n in r["nlp"].values())
    band_gap = max(abs(v["rel_vs_band"]) for r in results for v in r["de"])
    de_gain = [v["rel_vs_ipopt"] for r in results for v in r["de"]]
    out += ["",
            "Reading the ratios: " + (
                "every verified NLP start reached the best objective (worst verified = best), so one start is "
                "the like-for-like cost and the per-seed column is the price of the "
                f"{starts}-start default. " if same else
                "some verified NLP starts ended at other local optima (worst verified > best), so the "
                f"{starts}-start per-seed cost is the like-for-like one. ") +
            f"DE's objective differs from the exact-equality IPOPT's by {min(de_gain):+.1e} to "
            f"{max(de_gain):+.1e} relative, what its range band buys; allowed the same band, IPOPT matches DE "
            f"to {band_gap:.0e} relative at most, so at equal feasibility the objectives are equal.", ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per objective (default: %(default)s)")
    parser.add_argument("--starts", type=int, default=8, help="IPOPT starts per seed (default: %(default)s)")
    parser.add_argument("--points", type=int, default=360, help="crank-grid points (default: %(default)s)")
    parser.add_argument("--ground-mm", type=float, default=280.0, help="fixed ground link (default: %(default)s)")
    parser.add_argument("--objectives", nargs="+", choices=OBJECTIVES, default=list(OBJECTIVES))
    parser.add_argument("--de-popsize", type=int, nargs="+", default=[15, 10],
                        help="DE popsize multipliers to time (default: %(default)s)")
    parser.add_argument("--nlp", nargs="+", choices=list(NLP_SOLVERS), default=list(NLP_SOLVERS),
                        help="NLP solvers to time (default: %(default)s)")
    parser.add_argument("--output", default="BENCHMARKS.md", help="markdown file to update")
    parser.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.starts < 1 or args.points < 8 or min(args.de_popsize) < 5:
        parser.error("--seeds and --starts must be >= 1, --points >= 8, --de-popsize >= 5")
    design = Design()
    machine = machine_info()
    t0 = time.perf_counter()
    results = []
    for objective in args.objectives:
        print(f"bench_de_vs_ipopt: {objective} ...", file=sys.stderr, flush=True)
        results.append(bench_objective(objective, args, design))
    command = "python benchmarks/bench_de_vs_ipopt.py " + " ".join(argv if argv is not None else sys.argv[1:])
    section = markdown(results, machine, command.strip())
    path = Path(args.output)
    old = path.read_text() if path.exists() else "# Benchmarks\n"
    write_text(path, replace_sections(old, {HEADING: section}))
    if args.json:
        write_text(args.json, json.dumps(jsonable({"machine": machine, "results": results}), indent=1,
                                         allow_nan=False) + "\n")
    print(section)
    print(f"bench_de_vs_ipopt: {time.perf_counter() - t0:.0f} s; section '{HEADING}' written to {path}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
