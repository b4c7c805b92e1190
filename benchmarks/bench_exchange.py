"""Constraint exchange against the full-grid NLP, in the same run, on the same starts.

    python benchmarks/bench_exchange.py [--starts K] [--points 90 360 1440 3600]

Rewrites only the section "## Constraint exchange against the full-grid NLP" of
BENCHMARKS.md. For each N and objective both solvers are built once and solve the same
generated starts; the table gives median wall times of the IPOPT calls (the exchange
figure includes its numpy full-grid checks between rounds), their ratio, and whether the
two agree on the objective.
"""
from __future__ import annotations

import argparse
import sys

from bench_nlp import _machine_line, _median, growth_exponent, machine_info, write_sections

from formulation.problem import ProblemConfig
from solvers.exchange import ExchangeDesignSolver
from solvers.ipopt import IpoptDesignSolver
from solvers.starts import crank_rocker_starts

HEADING = "## Constraint exchange against the full-grid NLP"


def case(objective: str, points: int, starts: int, seed: int) -> dict:
    config = ProblemConfig(objective=objective, points=points)
    full, exchange = IpoptDesignSolver(config), ExchangeDesignSolver(config, full_solver=IpoptDesignSolver)
    a, b = [], []
    for x0 in crank_rocker_starts(starts, config, seed=seed):
        a.append(full.solve(x0))
        b.append(exchange.solve(x0))
    best_a = min((r.fun for r in a if r.success), default=float("nan"))
    best_b = min((r.fun for r in b if r.success), default=float("nan"))
    return {
        "objective": objective, "points": points, "starts": starts,
        "build_full_s": full.build_time_s, "build_exchange_s": exchange.build_time_s,
        "full_s": _median([r.wall_time_s for r in a]), "exchange_s": _median([r.wall_time_s for r in b]),
        "full_ok": sum(r.success for r in a), "exchange_ok": sum(r.success for r in b),
        "rounds": _median([r.extra.get("rounds", 0) for r in b]),
        "slots": max(r.extra.get("slots_used", 0) for r in b),
        "fallbacks": sum(bool(r.extra.get("fell_back_to_full_nlp")) for r in b),
        "best_full": best_a, "best_exchange": best_b,
    }


def markdown(rows, machine, command) -> str:
    out = [HEADING, "", f"`{command}`. Same starts for both solvers, serial; times are the "
           "median over the starts. *Agree* compares the best verified objective of each.", "",
           _machine_line(machine), "",
           "| objective | N | build full / exchange (s) | full NLP (ms) | exchange (ms) | speed-up | "
           "verified full / exchange | rounds (median) | slots used (max) | fallbacks | agree |",
           "|---|---:|---|---:|---:|---:|---|---:|---:|---:|---|"]
    for r in rows:
        agree = abs(r["best_full"] - r["best_exchange"]) <= 1e-6 * max(1.0, abs(r["best_full"]))
        out.append(f"| `{r['objective']}` | {r['points']} | {r['build_full_s']:.2f} / {r['build_exchange_s']:.2f} | "
                   f"{1000 * r['full_s']:.1f} | {1000 * r['exchange_s']:.1f} | {r['full_s'] / r['exchange_s']:.1f}x | "
                   f"{r['full_ok']} / {r['exchange_ok']} of {r['starts']} | {r['rounds']:g} | {r['slots']} | "
                   f"{r['fallbacks']} | {'yes' if agree else 'NO: %.6g vs %.6g' % (r['best_full'], r['best_exchange'])} |")
    for objective in dict.fromkeys(r["objective"] for r in rows):
        sub = [r for r in rows if r["objective"] == objective]
        out.append("")
        out.append(f"`{objective}`: growth exponent (log-log slope in N) full {growth_exponent([r['points'] for r in sub], [r['full_s'] for r in sub]):.2f}, "
                   f"exchange {growth_exponent([r['points'] for r in sub], [r['exchange_s'] for r in sub]):.2f}.")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--points", type=int, nargs="+", default=[90, 360, 1440, 3600])
    parser.add_argument("--objectives", nargs="+", default=["transmission", "torque", "compact"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default="BENCHMARKS.md")
    args = parser.parse_args(argv)
    rows = [case(o, n, args.starts, args.seed) for o in args.objectives for n in args.points]
    command = "python benchmarks/bench_exchange.py " + " ".join(argv if argv is not None else sys.argv[1:])
    text = markdown(rows, machine_info(), command.strip())
    write_sections(args.output, {HEADING: text})
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
