"""``DesignResult.to_dict`` against the path it replaced, in the same run, on the same results.

    python benchmarks/bench_result_dict.py [--points 360] [--starts 8] [--repeats 200]

Rewrites only the section "## Result to JSON data" of BENCHMARKS.md. The results are real
IPOPT solves (each start a verified or failed design with its constraint rows and
multipliers, as the robustness and comparison studies write them); each is turned into its
record's dict ``--repeats`` times by each path, the two paths alternating in rounds, and the
table gives the median time per call and the ratio. The replaced path (``dataclasses.asdict``
of every field, the rows popped after) is written here, as it stood at 9da4fb9, to time it;
tests/solvers/test_result_dict.py reads it from here to check that both give the same JSON
(so this module imports its sibling bench_nlp only when run).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import statistics
import sys
import time

import numpy as np

HEADING = "## Result to JSON data"
ROUNDS = 5


def _finite_or_none(obj):
    """The replaced path's JSON cleaning."""
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return _finite_or_none(obj.tolist())
    return obj


def asdict_path(result, with_constraints: bool = False) -> dict:
    d = dataclasses.asdict(result)
    d["lengths_mm"] = result.lengths_mm
    times = result.stroke_times
    d["time_ratio"], d["slow_stroke"] = times["time_ratio"], times["slow_stroke"]
    if not with_constraints:
        d.pop("constraints")
    return _finite_or_none(d)


def _per_call(fn, results, repeats: int) -> float:
    t0 = time.perf_counter()
    for _ in range(repeats):
        for r in results:
            fn(r)
    return (time.perf_counter() - t0) / (repeats * len(results))


def measure(points: int, starts: int, repeats: int) -> dict:
    from formulation.problem import ProblemConfig
    from solvers.ipopt import IpoptDesignSolver
    from solvers.starts import crank_rocker_starts

    config = ProblemConfig(objective="transmission", points=points)
    solver = IpoptDesignSolver(config)
    results = [solver.solve(x0) for x0 in crank_rocker_starts(starts, config, seed=0)]
    assert all(json.dumps(r.to_dict()) == json.dumps(asdict_path(r)) for r in results)
    old, new = [], []
    for _ in range(ROUNDS):  # alternating, so a change of the machine's load falls on both
        old.append(_per_call(asdict_path, results, repeats))
        new.append(_per_call(lambda r: r.to_dict(), results, repeats))
    rows = sum(len(v) for v in results[0].constraints.values())
    return {"points": points, "starts": starts, "repeats": repeats, "rows": rows,
            "extra_numbers": len(results[0].extra.get("lam_g", [])),
            "verified": sum(r.success for r in results),
            "old_s": statistics.median(old), "new_s": statistics.median(new)}


def markdown(m: dict, machine: dict, command: str, load: str) -> list[str]:
    from bench_nlp import _machine_line

    return [HEADING, "",
            f"`{command}`. {m['starts']} IPOPT results at N = {m['points']} ({m['verified']} verified; "
            f"{m['rows']} constraint rows and {m['extra_numbers']} multipliers each), each turned into "
            f"its record's dict (`to_dict()`, no rows) {m['repeats']} times per round, {ROUNDS} rounds "
            "alternating between the two paths; the median round. Both give the same JSON.", "",
            _machine_line(machine) + f" Load average before the run: {load}.", "",
            "| path | per call (ms) | ratio |", "|---|---:|---:|",
            f"| `asdict` of every field, rows popped after (before) | {1000 * m['old_s']:.3f} | 1 |",
            f"| one pass, rows never copied (`solvers.json_data.jsonable`) | {1000 * m['new_s']:.3f} | "
            f"{m['new_s'] / m['old_s']:.3f} |", "",
            f"The new path takes {m['new_s'] / m['old_s']:.2f} of the old one's time "
            f"({m['old_s'] / m['new_s']:.1f}x faster)."]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=360)
    parser.add_argument("--starts", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--output", default="BENCHMARKS.md")
    args = parser.parse_args(argv)
    from bench_nlp import machine_info, publish

    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    m = measure(args.points, args.starts, args.repeats)
    command = f"python benchmarks/bench_result_dict.py --points {args.points} --starts {args.starts} " \
              f"--repeats {args.repeats}"
    return publish(args.output, HEADING, markdown(m, machine_info(), command, load))


if __name__ == "__main__":
    sys.exit(main())
