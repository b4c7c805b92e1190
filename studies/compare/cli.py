"""``ankle-design compare``'s command line: generated from CompareConfig's fields
(:mod:`studies.command`: the options, a --config file, then the options given, checked
before anything is written), and the run with its printed findings and exit code: 0 done;
1 a case raised (:func:`studies.engine.report_errors`) or a row of this tool's solvers has
no verified design over its seeds (:func:`unverified_rows`); 2 bad input."""
from __future__ import annotations

import time

from .. import engine
from ..command import Command
from . import PAPER_SOLVERS, CompareConfig, run_study
from .outputs import write_outputs
from .summary import aggregate


def execute(args, prepared) -> int:
    """Run the study (resuming), write the outputs, print the findings."""
    config, out = prepared
    t0 = time.perf_counter()
    outcome = run_study(config, out, progress=not args.no_progress)
    summary = aggregate(outcome.records, config)
    write_outputs(summary, config, out, records=outcome.records)
    print(outcome.headline("compare", config.executor, time.perf_counter() - t0, out))
    print(f"  scale: {summary['scale']}")
    for f in summary["findings"]:
        print(f"  - {f}")
    print(f"  table {out / 'nlp_vs_de.tex'}, CSV {out / 'cases.csv'}, figures {out / 'designs.pdf'}, "
          f"{out / 'objective_vs_time.pdf'}, summary {out / 'summary.json'}")
    if summary["errors"]:
        print(f"  cases that raised: {', '.join(summary['errors'])}")
    if summary["errors"]:
        return engine.report_errors("compare", summary["errors"], out)
    return engine.report_failures("compare", "rows without a verified design", unverified_rows(summary),
                                  out / "cases.csv")


def unverified_rows(summary: dict) -> list[str]:
    """``objective/solver`` of each row of this tool's solvers (the paper's own DE readings
    are a reproduction, expected to fail) with no verified design over its seeds."""
    return [f"{r['objective']}/{r['solver']}" for r in summary["rows"]
            if r["solver"] not in PAPER_SOLVERS and not r["verified"]]


COMMAND = Command(
    CompareConfig, execute=execute, out="results/compare", order=("--config", "--seeds", "--out"),
    config_help="TOML file: CompareConfig's keys at the top level (seeds = [0, 1, 2], points = 720, "
    "ground_mm = 280.0, ...) and a [design] table (e.g. [design.load] force_n = 100, N); options given here "
    "override it (default: none)")
