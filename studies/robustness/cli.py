"""`ankle-design robustness`: its options and TOML file, generated from RobustnessConfig's
fields (:mod:`studies.command`), and the run printed as text or JSON rows. Exit codes: 0
done; 1 a case raised or a row of this tool's solvers has no verified design from any of its
starts (:func:`unverified_rows`); 2 bad input."""
from __future__ import annotations

import json
import time

from .. import engine
from ..command import Command
from solvers.json_data import jsonable
from . import PAPER_SOLVERS, RobustnessConfig, run_study
from .outputs import write_outputs
from .summary import aggregate

JSON_ROW_KEYS = ("objective", "solver", "variant", "generator", "unit", "starts", "verified", "success_rate",
                 "success_ci95", "best_fun", "best_lengths_mm", "optima", "smallest_violation", "failure_status",
                 "median_nit", "median_wall_time_s", "p90_wall_time_s")


def execute(args, prepared) -> int:
    config, out = prepared
    t0 = time.perf_counter()
    outcome = run_study(config, out, progress=not args.no_progress)
    wall = time.perf_counter() - t0
    summary = aggregate(outcome.records, config)
    write_outputs(summary, config, out, records=outcome.records, wall_time_s=wall)
    if args.json:
        print(json.dumps(jsonable({"rows": [{k: r[k] for k in JSON_ROW_KEYS} for r in summary["rows"]],
                                   "wall_time_s": wall}), allow_nan=False))
    else:
        print(outcome.headline("robustness", config.executor, wall, out))
        for f in summary["findings"]:
            print(f"  - {f}")
        print(f"  tables {out / 'robustness.tex'}, {out / 'robustness_optima.tex'}; CSV {out / 'cases.csv'}; "
              f"summary {out / 'summary.json'}")
    if summary["errors"]:
        return engine.report_errors("robustness", summary["errors"], out)
    return engine.report_failures("robustness", "rows without a verified design", unverified_rows(summary),
                                  out / "cases.csv")


def unverified_rows(summary: dict) -> list[str]:
    """``objective/solver/variant/generator`` of each row of this tool's solvers (the paper's
    own DE readings are a reproduction, expected to fail) none of whose starts ended verified."""
    return ["/".join(r[k] for k in ("objective", "solver", "variant", "generator")) for r in summary["rows"]
            if r["solver"] not in PAPER_SOLVERS and not r["verified"]]


COMMAND = Command(
    RobustnessConfig, execute=execute, out="results/robustness",
    out_help="output directory; records in DIR/records/ (default: %(default)s)",
    json_help='print one JSON object {"rows": [...], "wall_time_s": ...}',
    order=("--config", "--objectives", "--solvers", "--generators", "--starts", "--de-starts", "--seed", "--points",
           "--target-range-deg", "--jobs", "--out"),
    config_help="TOML file whose keys mirror RobustnessConfig (starts = 50, [[variants]] tables with name, "
    "target_range_deg, transmission_min_deg, ..., [design.load] ...); options given here override it (default: none)")
