"""``ankle-design tradeoff``'s command line: generated from TradeoffConfig's fields
(:mod:`studies.command`: the options, a --config file, then the options given, checked
before anything is written), and the run with its findings (or ``--json``) and exit code:
0 a front of verified points, 1 no front (an anchor not verified) or a case that raised,
2 bad input."""
from __future__ import annotations

import json
import time

from .. import engine
from ..command import Command
from solvers.json_data import jsonable
from . import TradeoffConfig, run_study
from .outputs import has_front, summarise, write_outputs


def execute(args, prepared) -> int:
    """Run both stages (resuming), write the outputs, print the findings or the JSON."""
    config, out = prepared
    t0 = time.perf_counter()
    run = run_study(config, out, progress=not args.no_progress)
    summary = summarise(run, config)
    wall = time.perf_counter() - t0
    doc = write_outputs(summary, config, out, wall_time_s=wall, run=run)
    if args.json:
        print(json.dumps(jsonable(doc), allow_nan=False))
    else:
        cases = len(run["anchors"].records) + (len(run["chains"].records) if run["chains"] else 0)
        print(f"tradeoff: {cases} cases ({run['ran']} run, {run['reused']} reused) on "
              f"{config.executor.describe()} in {wall:.1f} s -> {out}/")
        for f in summary["findings"]:
            print(f"  - {f}")
        print(f"  front {out / 'front.csv'}, table {out / 'tradeoff.tex'}, figure {out / 'front.pdf'}, "
              f"JSON {out / 'tradeoff.json'}")
    code = engine.report_errors("tradeoff", summary["errors"], out)
    return code or (0 if has_front(summary) else 1)


COMMAND = Command(
    TradeoffConfig, execute=execute, out="results/tradeoff", json_help="print tradeoff.json's content as one JSON object",
    config_help="TOML file: TradeoffConfig's keys at the top level (objectives = [\"transmission\", \"compact\"], "
    "points = 11, ...); options given here override it (default: none)")
