"""``ankle-design classical``'s command line: generated from ClassicalConfig's fields
(:mod:`studies.command`: the options, a --config file, then the options given, checked
before anything is written), and the run with its printed findings and exit code: 0 done,
1 a case raised (:func:`studies.engine.report_errors`) or a cell's NLP ended without a
verified design from any of its starts, 2 bad input."""
from __future__ import annotations

import time

from .. import engine
from ..command import Command
from . import ClassicalConfig, run_study
from .outputs import aggregate, write_outputs


def execute(args, prepared) -> int:
    """Run the study (resuming), write the outputs, print the findings."""
    config, out = prepared
    t0 = time.perf_counter()
    outcome = run_study(config, out, progress=not args.no_progress)
    summary = write_outputs(aggregate(outcome.records, config), config, out)
    print(outcome.headline("classical", config.executor, time.perf_counter() - t0, out))
    for f in summary["findings"]:
        print(f"  - {f}")
    print(f"  table {out / 'classical.tex'}, chart {out / 'classical_chart.pdf'}, CSV {out / 'cases.csv'}, "
          f"summary {out / 'summary.json'}")
    if summary["errors"]:
        return engine.report_errors("classical", summary["errors"], out)
    return engine.report_failures("classical", "cells without a verified design", summary["unverified"],
                                  out / "cases.csv")


COMMAND = Command(
    ClassicalConfig, execute=execute, out="results/classical",
    config_help="TOML file: ClassicalConfig's keys at the top level (swings_deg = [40.0, 80.0], time_ratios = "
    "[1.0, 1.2], ground_mm = 100.0, ...); options given here override it (default: none)")
