"""`ankle-design reproduce`: its options and TOML file, the configuration they make, and the
job's run printed section by section."""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from formulation.grashof import require_crank_rocker
from formulation.problem import MAX_POINTS

from .. import engine
from ..config import ReproduceConfig, load_config
from ..engine import RECORDS_DIR
from ..validate import check_count, naming, prepare_out_dir
from .job import SECTIONS, reproduce, sections_to_run


def add_arguments(parser: argparse.ArgumentParser) -> None:
    d = ReproduceConfig()
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output directory, created after every other input is checked "
                        f"(default: the config's out_dir, {d.out_dir}/)")
    parser.add_argument("--quick", action="store_true",
                        help=f"a fast run for tests: {d.quick_points} crank angles for the "
                        f"figures (default {d.points}), {d.quick_comparison_points} for the "
                        f"paper comparisons (default {d.comparison_points}), "
                        f"{d.quick_animation_frames} animation frames (default {d.animation_frames})")
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="TOML file whose keys mirror ReproduceConfig, e.g. points = 720 or "
                        "[design.load] force_n = 100 (N); unknown keys are errors "
                        "(default: none, the paper's values)")
    parser.add_argument("--points", type=int, default=None, metavar="N",
                        help=f"crank angles over one turn for the figures and headline numbers, "
                        f"4..{MAX_POINTS} (also the NLP grid of nlp_vs_de) (default: the config's, {d.points})")
    parser.add_argument("--only", nargs="+", metavar="SECTION", default=None,
                        help="run only these sections (default: all: "
                        f"{', '.join(s.name for s in SECTIONS)})")
    parser.add_argument("--no-pdf", action="store_true",
                        help="write report.tex but do not run pdflatex (default: compile when "
                        "pdflatex is on PATH)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    engine.add_executor_arguments(parser)
    parser.add_argument("--fresh", action="store_true",
                        help="run every section again (default: reuse the sections an earlier run "
                        "into the same --out finished with the same settings and code)")


def config_from_args(args) -> ReproduceConfig:
    if args.points is not None:
        check_count("--points", args.points, 4, MAX_POINTS, "also the NLP grid of nlp_vs_de")
    engine.Executor.of(args.jobs, args.scheduler)  # a bad --jobs or --scheduler named as given
    config = load_config(ReproduceConfig, args.config)
    changes = {}
    if args.out is not None:
        changes["out_dir"] = args.out
    if args.quick:
        changes["quick"] = True
    if args.points is not None:
        changes["quick_points" if (args.quick or config.quick) else "points"] = args.points
    if args.no_pdf:
        changes["compile_pdf"] = False
    if args.jobs is not None:
        changes["jobs"] = args.jobs
    if args.scheduler is not None:
        changes["scheduler"] = args.scheduler
    return dataclasses.replace(config, **changes) if changes else config


def prepare(args) -> ReproduceConfig:
    """Every check of the input, then the output directory: the configuration."""
    config = config_from_args(args)
    sections_to_run(args.only)  # unknown section names are errors before anything is written
    with naming("design.lengths"):
        require_crank_rocker(config.design.lengths)
    engine.check_scheduler(args)
    prepare_out_dir(config.out_dir, "--out" if args.out is not None else "out_dir")
    return config


def execute(args, config: ReproduceConfig) -> int:
    summary = reproduce(config, only=args.only, progress=not args.no_progress, resume=not args.fresh)
    out = Path(config.out_dir)
    card = summary["scorecard"][-1] if summary["scorecard"] else None
    n = len(summary["sections"])
    reused = sum(sec["reused"] for sec in summary["sections"].values())
    print(f"reproduce: {n} section{'' if n == 1 else 's'} ({reused} reused from an earlier run) in "
          f"{summary['wall_time_s']:.1f} s -> {out}/")
    for name, sec in summary["sections"].items():
        line = f"  {name:<14} {sec['status']:<7} {sec['wall_time_s']:6.2f} s" + (" (reused)" if sec["reused"] else "")
        print(line + (f"  {sec['error']}" if sec["error"] else ""))
    pre = summary.get("prefetch")
    if pre and pre.get("wall_time_s") is not None:
        print(f"  the studies of {', '.join(pre['sections'])} ran on {pre['executor']} alongside the other "
              f"sections, {pre['wall_time_s']:.1f} s from the start")
    if card:
        print(f"  paper's numbers reproduced: {card['reproduced']} of {card['rows']} "
              f"(tables/scorecard.tex)")
    rep = summary["report"]
    print(f"  report: {out / 'report.tex'}; PDF {rep['status']}: {rep['message']}")
    print(f"  summary: {out / 'summary.json'}")
    failed = [name for name, sec in summary["sections"].items() if sec["status"] != "ok"]
    if failed:
        print(f"ankle-design reproduce: error: section{'' if len(failed) == 1 else 's'} "
              f"{', '.join(failed)} failed; tracebacks in {out / RECORDS_DIR}/", file=sys.stderr)
    return 0 if summary["status"] == "ok" else 1
