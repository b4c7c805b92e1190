"""Every solver path against DE, in one run and on the same starts: time of the whole
``solve()`` call (verification included), before-and-after columns for each speed change,
the growth with the grid size, multi-start reliability, and the CLI's start-up.

    python benchmarks/bench_speed.py [--starts 20] [--reliability-starts 200] [--de-seeds 3]
                                     [--points 90 360 1440 3600] [--output BENCHMARKS.md] [--quick]

Rewrites only the "## Speed: ..." sections of BENCHMARKS.md. The paths, each a change on
the one before it (so each pair of neighbouring rows is a before-and-after):

1. ``ipopt, autodiff``: IPOPT with CasADi's AD of the whole N-angle SX graph (the earlier build);
2. ``ipopt, structured``: derivatives from the small per-angle Functions, interpreted;
3. ``ipopt, structured+compiled``: the same Functions compiled to C (solvers.compiled);
4. ``sqp, cold``: sqpmethod + qpOASES on the same NLP from the start, IPOPT as fall-back;
5. ``sqp``: the same, started from the constraint-exchange optimum (solvers.sqp's presolve);
   ``sqp, interpreted``: the same without a C compiler (the fall-back of solvers.compiled);
6. ``ipopt-exchange`` / 7. ``sqp-exchange``: constraint exchange with either inner solver;
8. ``de``: scipy's differential evolution on the same problem (solvers.de.solve_de, its
   settings untouched), one run per seed.

Ratios are DE's median time over each path's median, per objective, in this run.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_nlp import _machine_line, growth_exponent, machine_info, write_sections

from formulation.design import Design
from formulation.problem import OBJECTIVES, ProblemConfig
from solvers.exchange import ExchangeDesignSolver
from solvers.ipopt import IpoptDesignSolver
from solvers.result import active_names
from solvers.sqp import SqpDesignSolver
from solvers.starts import crank_rocker_starts
from solvers.verify import verify

PATHS_HEADING = "## Speed: every solver path against DE"
GROWTH_HEADING = "## Speed: growth with the grid size"
RELIABILITY_HEADING = "## Speed: multi-start reliability"
STARTUP_HEADING = "## Speed: start-up of the command line"

PATHS = {
    "ipopt, autodiff": lambda c: IpoptDesignSolver(c, derivatives="autodiff"),
    "ipopt, structured": lambda c: IpoptDesignSolver(c, compile=False),
    "ipopt, structured+compiled": lambda c: IpoptDesignSolver(c),
    "sqp, cold": lambda c: SqpDesignSolver(c, presolve=False),
    "sqp": lambda c: SqpDesignSolver(c),
    "sqp, interpreted": lambda c: SqpDesignSolver(c, compile=False),
    "ipopt-exchange": lambda c: ExchangeDesignSolver(c, inner="ipopt", full_solver=IpoptDesignSolver),
    "sqp-exchange": lambda c: ExchangeDesignSolver(c, inner="sqp", full_solver=IpoptDesignSolver),
}
FULL_GRID = ("ipopt, structured+compiled", "sqp")
EXCHANGE = ("ipopt-exchange", "sqp-exchange")


def median_ms(values) -> float:
    return 1000.0 * statistics.median(values) if values else float("nan")


def time_path(name: str, config: ProblemConfig, starts) -> dict:
    t0 = time.perf_counter()
    solver = PATHS[name](config)
    build = time.perf_counter() - t0
    solver.solve(starts[0])  # a first call loads what is loaded lazily; not timed
    walls, nlpsol, results = [], [], []
    for x0 in starts:
        t0 = time.perf_counter()
        r = solver.solve(x0)
        walls.append(time.perf_counter() - t0)
        nlpsol.append(r.extra.get("nlpsol_time_s", float("nan")))
        results.append(r)
    return {"path": name, "build_s": build, "solve_ms": median_ms(walls),
            "nlpsol_ms": median_ms([v for v in nlpsol if v == v]),
            "verified": sum(r.success for r in results), "starts": len(results),
            "fallbacks": sum(r.extra.get("fast_path") == "ipopt fallback" or bool(r.extra.get("inner_fallbacks"))
                             for r in results),
            "best": min((r.fun for r in results if r.success), default=float("nan")), "results": results}


def time_verify(config: ProblemConfig, result, repeat: int = 50) -> dict:
    """The fine-grid check and the named-constraint report of one result, alone."""
    times, names = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        verify(result.x, config)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        active_names(result.constraints, 1e-6)
        names.append(time.perf_counter() - t0)
    return {"verify_ms": median_ms(times), "active_names_ms": median_ms(names)}


def time_de(config: ProblemConfig, seeds: int) -> dict:
    from solvers.de import solve_de

    walls, ok = [], 0
    for seed in range(seeds):
        t0 = time.perf_counter()
        r = solve_de(config, Design(), seed=seed)
        walls.append(time.perf_counter() - t0)
        ok += r.success
    return {"path": "de", "solve_ms": median_ms(walls), "verified": ok, "starts": seeds}


def paths_section(objectives, points, n_starts, de_seeds, machine, command) -> tuple[str, dict]:
    lines = [PATHS_HEADING, "", f"`{command}`", "", _machine_line(machine), "",
             f"N = {points}; {n_starts} Sobol crank-rocker starts (seed 0) per objective, the same for "
             "every path; times are medians of the whole `solve()` call (fine-grid verification "
             "and the result included), `nlpsol` the solver's part; DE: one run per seed.", "",
             "| objective | path | build s | solve() ms | nlpsol ms | verified | fall-backs | DE / path |",
             "|---|---|---|---|---|---|---|---|"]
    summary = {}
    for objective in objectives:
        config = ProblemConfig(objective=objective, points=points)
        starts = crank_rocker_starts(n_starts, config, seed=0)
        rows = [time_path(name, config, starts) for name in PATHS]
        de = time_de(config, de_seeds)
        for row in rows:
            ratio = de["solve_ms"] / row["solve_ms"]
            lines.append(f"| {objective} | {row['path']} | {row['build_s']:.3f} | {row['solve_ms']:.1f} | "
                         f"{row['nlpsol_ms']:.1f} | {row['verified']}/{row['starts']} | {row['fallbacks']} | "
                         f"{ratio:.0f}x |")
        lines.append(f"| {objective} | de | - | {de['solve_ms']:.0f} | - | {de['verified']}/{de['starts']} | - | 1x |")
        sqp = next(r for r in rows if r["path"] == "sqp")
        check = time_verify(config, next(r for r in sqp["results"] if r.success))
        summary[objective] = {"rows": rows, "de": de, **check}
    lines += ["", "Verification and the named-constraint report of one result, alone (median of 50):", "",
              "| objective | verify() ms | active_names ms |", "|---|---|---|"]
    for objective, s in summary.items():
        lines.append(f"| {objective} | {s['verify_ms']:.2f} | {s['active_names_ms']:.2f} |")
    lines += ["", "Goals, as ratios in this run: DE / full grid >= 100x, DE / exchange >= 500x.", ""]
    for objective, s in summary.items():
        by = {r["path"]: r for r in s["rows"]}
        full = max(s["de"]["solve_ms"] / by[p]["solve_ms"] for p in FULL_GRID)
        exch = max(s["de"]["solve_ms"] / by[p]["solve_ms"] for p in EXCHANGE)
        lines.append(f"- {objective}: DE / fastest full grid {full:.0f}x ({'met' if full >= 100 else 'NOT met'}); "
                     f"DE / fastest exchange {exch:.0f}x ({'met' if exch >= 500 else 'NOT met'})")
    return "\n".join(lines) + "\n", summary


def growth_section(points_list, n_starts, machine, command, objective="transmission") -> str:
    names = ("ipopt, autodiff", "ipopt, structured+compiled", "sqp, cold", "sqp", "sqp-exchange")
    lines = [GROWTH_HEADING, "", f"`{command}`", "", _machine_line(machine), "",
             f"Objective {objective}; {n_starts} starts per N; median solve() ms (build s).", "",
             "| path | " + " | ".join(f"N = {n}" for n in points_list) + " | exponent |",
             "|---|" + "---|" * (len(points_list) + 1)]
    for name in names:
        times, cells = [], []
        for n in points_list:
            config = ProblemConfig(objective=objective, points=n)
            row = time_path(name, config, crank_rocker_starts(n_starts, config, seed=0))
            times.append(row["solve_ms"])
            cells.append(f"{row['solve_ms']:.1f} ({row['build_s']:.2f})")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {growth_exponent(points_list, times):.2f} |")
    return "\n".join(lines) + "\n"


def reliability_section(objectives, points, n_starts, machine, command) -> str:
    lines = [RELIABILITY_HEADING, "", f"`{command}`", "", _machine_line(machine), "",
             f"N = {points}; {n_starts} Sobol crank-rocker starts (seed 1) per objective. Verified: "
             "`success` (converged and feasible on the 0.01 deg grid). At the optimum: the objective within "
             "1e-7 relative of the best verified value any path found from these starts.", "",
             "| objective | path | verified | at the optimum | fall-backs to IPOPT | median solve() ms |",
             "|---|---|---|---|---|---|"]
    for objective in objectives:
        config = ProblemConfig(objective=objective, points=points)
        starts = crank_rocker_starts(n_starts, config, seed=1)
        rows = [time_path(name, config, starts) for name in ("ipopt, structured+compiled", "sqp, cold", "sqp",
                                                               "sqp-exchange")]
        best = min(r["best"] for r in rows)
        for row in rows:
            at = sum(r.success and abs(r.fun - best) <= 1e-7 * abs(best) for r in row["results"])
            lines.append(f"| {objective} | {row['path']} | {row['verified']}/{row['starts']} "
                         f"({100 * row['verified'] / row['starts']:.1f} %) | {at} | {row['fallbacks']} | "
                         f"{row['solve_ms']:.1f} |")
    return "\n".join(lines) + "\n"


def startup_section(machine, command, repeat: int = 10) -> str:
    """The CLI as whole processes on one cache folder of this run (its libraries compiled
    by a first, untimed process): with the Sobol draws stored (the usual case) and with
    them deleted before each process (which then imports scipy.stats to draw them)."""
    cmd = [sys.executable, "-m", "studies.cli", "optimize", "--starts", "1", "--json"]
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "ANKLE_DESIGN_CACHE": tmp}
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        warm, cold = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, env=env)
            warm.append(time.perf_counter() - t0)
        for _ in range(repeat):
            for drawn in Path(tmp).glob("sobol-scipy-*"):
                shutil.rmtree(drawn)
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, env=env)
            cold.append(time.perf_counter() - t0)
    imports = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import studies.cli, studies.optimize, solvers.registry, "
                        "solvers.ipopt, solvers.multistart, solvers.starts"], check=True)
        imports.append(time.perf_counter() - t0)
    bare = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        bare.append(time.perf_counter() - t0)
    return "\n".join([
        STARTUP_HEADING, "", f"`{command}`", "", _machine_line(machine), "",
        f"Median of {repeat} processes each:", "",
        "| what | s |", "|---|---|",
        f"| `python -m studies.cli optimize --starts 1 --json` (whole process) | {statistics.median(warm):.3f} |",
        f"| the same, the Sobol draws not in the cache folder (drawn with scipy.stats, stored) | "
        f"{statistics.median(cold):.3f} |",
        f"| the imports of that path alone | {statistics.median(imports):.3f} |",
        f"| `python -c pass` | {statistics.median(bare):.3f} |",
        "", "Goal: the whole process <= 0.8 s.", ""])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--starts", type=int, default=20)
    parser.add_argument("--reliability-starts", type=int, default=200)
    parser.add_argument("--de-seeds", type=int, default=3)
    parser.add_argument("--points", type=int, nargs="+", default=[90, 360, 1440, 3600])
    parser.add_argument("--objectives", nargs="+", default=list(OBJECTIVES))
    parser.add_argument("--output", default=str(Path(__file__).resolve().parent.parent / "BENCHMARKS.md"))
    parser.add_argument("--quick", action="store_true", help="a smoke run: few starts, small grids")
    args = parser.parse_args(argv)
    if args.quick:
        args.starts, args.reliability_starts, args.de_seeds, args.points = 3, 4, 1, [36, 72]
    machine = machine_info()
    command = "python benchmarks/bench_speed.py " + " ".join(argv if argv is not None else sys.argv[1:])
    n = 360 if not args.quick else 72
    sections = {}
    text, _ = paths_section(args.objectives, n, args.starts, args.de_seeds, machine, command.strip())
    sections[PATHS_HEADING] = text
    print(text, flush=True)
    sections[GROWTH_HEADING] = growth_section(args.points, max(3, args.starts // 4), machine, command.strip())
    print(sections[GROWTH_HEADING], flush=True)
    sections[RELIABILITY_HEADING] = reliability_section(args.objectives, n, args.reliability_starts, machine,
                                                        command.strip())
    print(sections[RELIABILITY_HEADING], flush=True)
    sections[STARTUP_HEADING] = startup_section(machine, command.strip())
    print(sections[STARTUP_HEADING], flush=True)
    if not args.quick:
        write_sections(args.output, sections)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
