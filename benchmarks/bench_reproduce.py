"""The main job as a whole command, ``ankle-design reproduce`` (with its PDF), timed with
``/usr/bin/time -v``: wall time, CPU (user + system, every process it waited for), the peak
resident set (its largest process) and each section's time from ``summary.json``.

* ``--code NAME=TREE`` (repeatable): source trees run alternately in one sitting (``PYTHONPATH``
  set to each; the package installed editable elsewhere is shadowed), ``--rounds`` times each:
  the before/after table, ratios from the same sitting;
* ``--first-run`` (with ``--code``): each tree's job on an empty compile cache (a new
  machine's first run: ``ANKLE_DESIGN_CACHE`` a fresh directory) and then on that cache filled
  (every later run), the trees alternating, so a new machine's extra cost and the change's
  ratios come from one sitting; rewrites "## The main job: its first run";
* ``--growth``: the job of this tree at other settings, one at a time from the defaults:
  DE's seeds in nlp_vs_de (``studies.compare.REPRODUCE_DE_SEEDS``), the crank grid
  (``--points``), the accommodation section's people (``SECTION_PEOPLE``); the constants are
  set in the command's own process before it runs (``python -c``), so the whole command is
  still what is timed.

    python benchmarks/bench_reproduce.py --code before=/tmp/old-tree --code after=. --rounds 2
    python benchmarks/bench_reproduce.py --code before=/tmp/old-tree --code after=. --first-run
    python benchmarks/bench_reproduce.py --growth

Every run's tables are checked against the full golden files (``tests/golden/reproduce/``,
as ``tests/studies/test_reproduce_golden.py`` reads them): a row whose tables differ says so.

Rewrites the sections "## The main job" and "## The main job: growth" of BENCHMARKS.md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_nlp import _machine_line, machine_info, publish

HEADING = "## The main job"
GROWTH_HEADING = "## The main job: growth"
FIRST_RUN_HEADING = "## The main job: its first run"
REPO = Path(__file__).resolve().parent.parent
GOLDEN = REPO / "tests" / "golden" / "reproduce"
TIME_FIELDS = {"wall_s": r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", "user_s": r"User time \(seconds\): (\S+)",
               "system_s": r"System time \(seconds\): (\S+)", "peak_rss_kb": r"Maximum resident set size \(kbytes\): (\d+)"}


def _seconds(text: str) -> float:
    parts = [float(p) for p in text.split(":")]
    return sum(p * 60 ** i for i, p in enumerate(reversed(parts)))


def job_code(out: Path, argv=(), setup: str = "") -> str:
    """The ``python -c`` program of one ``reproduce`` into ``out``: ``setup`` (Python statements,
    e.g. a constant set; empty: none) run in the command's own process before it."""
    statements = ["import sys", *([setup] if setup.strip() else []), "from studies.cli import main",
                  f"sys.exit(main(['reproduce', '--out', {str(out)!r}, '--no-progress', *{list(argv)!r}]))"]
    return "; ".join(statements)


def job_command(code: str) -> list[str]:
    """The whole command timed: ``python -c code`` under ``/usr/bin/time -v``."""
    return ["/usr/bin/time", "-v", sys.executable, "-c", code]


#: a record of DE (ours) in nlp_vs_de, ``<objective>-de-seed<k>.json`` (not the paper's DE readings,
#: ``paper-de-paper-printed-seed<k>.json``, which run on every seed)
DE_RECORD = re.compile(r"^[a-z]+-de-seed\d+\.json$")


def settings_run(out: Path) -> dict:
    """What a finished job ran with, read from its outputs: the crank grid (summary.json), the
    people of the accommodation section (its table's caption) and the seeds DE (ours) ran on in
    nlp_vs_de (its records, per objective)."""
    summary = json.loads((out / "summary.json").read_text())
    caption = (out / "tables" / "accommodation_shares.tex")
    people = re.search(r"among (\d+) adults", caption.read_text()) if caption.exists() else None
    records = out / "data" / "nlp_vs_de" / "records"
    de = [p.name for p in records.glob("*.json") if DE_RECORD.match(p.name)] if records.exists() else []
    per_objective = {o: sum(n.startswith(f"{o}-de-seed") for n in de) for o in {n.split("-de-seed")[0] for n in de}}
    seeds = set(per_objective.values())
    return {"points": summary["config"]["points"], "people": int(people.group(1)) if people else None,
            "de_seeds": (seeds.pop() if len(seeds) == 1 else per_objective) if per_objective else None}


def tables_differing(out: Path, golden_dir: Path = GOLDEN) -> list[str] | None:
    """The tables of a finished job whose cells differ from the golden files (missing or extra
    ones included), [] when all equal; None when ``golden_dir`` has none (a quick job's, or no
    goldens). Read as the golden test reads them (``tests/table_cells.py``)."""
    if not any(golden_dir.glob("*.tsv")):
        return None
    sys.path.insert(0, str(REPO / "tests"))
    try:
        from table_cells import golden_of
    finally:
        sys.path.remove(str(REPO / "tests"))
    written = {p.stem: golden_of(p) for p in (out / "tables").glob("*.tex")}
    golden = {p.stem: p.read_text(encoding="utf-8") for p in golden_dir.glob("*.tsv")}
    return sorted(n for n in set(written) | set(golden) if written.get(n) != golden.get(n))


def run_job(tree: Path, argv=(), setup: str = "", timeout_s: float = 1800.0, expect: dict | None = None,
            cache: Path | None = None) -> dict:
    """One ``reproduce`` into a fresh directory with ``tree``'s code; ``setup``: Python run in the
    command's process first (a constant set); ``cache``: the compile cache it uses
    (``ANKLE_DESIGN_CACHE``; None: the environment's). Returns the times, memory, load, sections,
    the tables that differ from the goldens (:func:`tables_differing`) and the settings the job
    ran with (:func:`settings_run`); raises when they are not ``expect``'s (a setting that did
    not take effect would time the defaults under another name)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "results"
        code = job_code(out, argv, setup)
        env = {**os.environ, "PYTHONPATH": str(tree), **({"ANKLE_DESIGN_CACHE": str(cache)} if cache else {})}
        load = os.getloadavg()[0]
        # cwd: the temporary directory, since ``python -c`` puts the working directory first on
        # sys.path: run from a source tree, that tree's code would shadow ``tree``'s
        proc = subprocess.run(job_command(code), env=env, cwd=tmp, capture_output=True, text=True, timeout=timeout_s)
        if proc.returncode != 0:
            raise RuntimeError(f"reproduce with {tree} exited {proc.returncode}: {proc.stderr[-2000:]}")
        got = {k: re.search(p, proc.stderr).group(1) for k, p in TIME_FIELDS.items()}
        summary = json.loads((out / "summary.json").read_text())
        ran = settings_run(out)
        differing = tables_differing(out) if not argv and not setup.strip() else None
    wrong = {k: (v, ran[k]) for k, v in (expect or {}).items() if ran[k] != v}
    if wrong:
        raise RuntimeError(f"reproduce {' '.join(argv)} {setup!r} ran with other settings (wanted, got): {wrong}")
    row = {"settings": ran, "wall_s": _seconds(got["wall_s"]), "cpu_s": float(got["user_s"]) + float(got["system_s"]),
           "peak_rss_mb": int(got["peak_rss_kb"]) / 1024, "load_before": load, "load_after": os.getloadavg()[0],
           "sections": {k: v["wall_time_s"] for k, v in summary["sections"].items()},
           "prefetch_s": (summary.get("prefetch") or {}).get("wall_time_s"), "job_s": summary["wall_time_s"],
           "tables_differing": differing}
    print(f"{tree} {' '.join(argv)} {setup}: {row['wall_s']:.1f} s wall, {row['cpu_s']:.1f} s CPU, "
          f"{row['peak_rss_mb']:.0f} MB, load {load:.1f}, tables differing from the goldens: {differing}",
          file=sys.stderr)
    return row


def _med(rows, key):
    return statistics.median(r[key] for r in rows)


def compare_markdown(runs: dict, machine: dict, rounds: int) -> list[str]:
    names = list(runs)
    loads = [r[k] for rs in runs.values() for r in rs for k in ("load_before", "load_after")]
    out = [HEADING, "", f"`python benchmarks/bench_reproduce.py {' '.join(f'--code {n}=...' for n in names)} "
           f"--rounds {rounds}`: `ankle-design reproduce` (PDF included) into a fresh directory, the trees run "
           "alternately; wall, CPU (user + system of every process) and peak resident set (the largest process) "
           "of the whole command by `/usr/bin/time -v`; a section's time is its own (`summary.json`): the "
           "sections whose studies run ahead on the pool (nlp_vs_de, robustness, classical) count only their "
           "tables and figures there, the pool's time is the \"studies ahead\" row. Medians over the rounds.", "",
           _machine_line(machine) + f" Load average (1 min) at the starts and ends: {min(loads):.1f}-{max(loads):.1f} "
           "(2 cores: above about 1, other work shared them, so the walls are upper bounds; compare the ratios).", "",
           "| | " + " | ".join(names) + (" | " + f"{names[-1]} / {names[0]}" if len(names) > 1 else "") + " |",
           "|---|" + "---:|" * (len(names) + (len(names) > 1))]

    def line(label, values, fmt):
        ratio = f" | {values[-1] / values[0]:.2f}" if len(values) > 1 and values[0] else (" |" if len(values) > 1 else "")
        return f"| {label} | " + " | ".join(fmt.format(v) for v in values) + ratio + " |"

    out.append(line("wall (s)", [_med(runs[n], "wall_s") for n in names], "{:.1f}"))
    out.append(line("CPU, every process (s)", [_med(runs[n], "cpu_s") for n in names], "{:.1f}"))
    out.append(line("peak resident set (MB)", [_med(runs[n], "peak_rss_mb") for n in names], "{:.0f}"))
    out.append(line("studies ahead, from the start (s)",
                    [statistics.median(r["prefetch_s"] or 0.0 for r in runs[n]) for n in names], "{:.1f}"))
    sections = list(runs[names[-1]][0]["sections"])
    for s in sections:
        out.append(line(f"section {s} (s)", [statistics.median(r["sections"].get(s, 0.0) for r in runs[n])
                                              for n in names], "{:.2f}"))
    out.append("")
    return out


def first_run_markdown(runs: dict, machine: dict, rounds: int) -> list[str]:
    """The first-run table: per tree, the job on an empty compile cache and on the filled one
    (``runs[(tree, "empty" | "filled")]``: rows), the last tree against the first."""
    names = list(dict.fromkeys(n for n, _ in runs))
    loads = [r[k] for rs in runs.values() for r in rs for k in ("load_before", "load_after")]
    checks = [r["tables_differing"] for rs in runs.values() for r in rs]
    tables = ("every run's tables equal the full golden files (`tests/golden/reproduce/`)" if all(c == [] for c in checks)
              else f"tables differing from the full golden files, per run: {checks}")
    cols = [(n, c) for c in ("empty", "filled") for n in names]
    out = [FIRST_RUN_HEADING, "", f"`python benchmarks/bench_reproduce.py {' '.join(f'--code {n}=...' for n in names)} "
           f"--first-run --rounds {rounds}`: `ankle-design reproduce` (PDF included) into a fresh directory, first with an "
           "empty compile cache (a fresh `ANKLE_DESIGN_CACHE`: a new machine's first run, every NLP structure compiled) "
           "then with the cache that run filled (every later run), the trees alternating in one sitting; wall, CPU "
           "(user + system of every process, the C compiler's included) and peak resident set (the largest process) by "
           f"`/usr/bin/time -v`; medians over the rounds; {tables}.", "",
           _machine_line(machine) + f" Load average (1 min) at the starts and ends: {min(loads):.1f}-{max(loads):.1f} "
           "(2 cores: above about 1, other work shared them; the CPU seconds and the ratios are what carry over).", "",
           "| | " + " | ".join(f"{n}, {c} cache" for n, c in cols)
           + "".join(f" | {names[-1]} / {names[0]}, {c}" for c in ("empty", "filled")) + " |",
           "|---|" + "---:|" * (len(cols) + 2)]
    for label, key, fmt in (("wall (s)", "wall_s", "{:.1f}"), ("CPU, every process (s)", "cpu_s", "{:.1f}"),
                            ("peak resident set (MB)", "peak_rss_mb", "{:.0f}"),
                            ("studies ahead, from the start (s)", "prefetch_s", "{:.1f}")):
        values = {col: statistics.median(r[key] or 0.0 for r in runs[col]) for col in cols}
        ratios = [values[(names[-1], c)] / values[(names[0], c)] if values[(names[0], c)] else float("nan")
                  for c in ("empty", "filled")]
        out.append(f"| {label} | " + " | ".join(fmt.format(values[c]) for c in cols)
                   + "".join(f" | {q:.2f}" for q in ratios) + " |")
    for s in runs[cols[-1]][0]["sections"]:
        values = [statistics.median(r["sections"].get(s, 0.0) for r in runs[c]) for c in cols]
        out.append(f"| section {s} (s) | " + " | ".join(f"{v:.2f}" for v in values) + " | | |")
    out.append("")
    return out


def first_run_sitting(trees: dict, rounds: int) -> dict:
    """Per round, each tree on a fresh empty cache, then each again on the cache its run filled."""
    runs = {(n, c): [] for c in ("empty", "filled") for n in trees}
    with tempfile.TemporaryDirectory(prefix="bench-cache-") as caches:
        for k in range(rounds):
            for mode in ("empty", "filled"):
                for name, tree in trees.items():
                    cache = Path(caches) / f"{name}-{k}"
                    if mode == "empty":
                        cache.mkdir()
                    runs[(name, mode)].append(run_job(Path(tree).resolve(), cache=cache))
                    time.sleep(2)
    return runs


DEFAULTS = {"points": 360, "people": 20_000, "de_seeds": 3}
#: label, the command's arguments, the setup, what the job must have run with
GROWTH = [("defaults", (), "", DEFAULTS),
          ("DE seeds 10 (every seed)", (), "import studies.compare as c; c.REPRODUCE_DE_SEEDS = 10",
           {**DEFAULTS, "de_seeds": 10}),
          ("grid 720", ("--points", "720"), "", {**DEFAULTS, "points": 720}),
          ("people 50 000", (), "import studies.accommodation.section as a; a.SECTION_PEOPLE = 50_000",
           {**DEFAULTS, "people": 50_000}),
          ("people 100 000", (), "import studies.accommodation.section as a; a.SECTION_PEOPLE = 100_000",
           {**DEFAULTS, "people": 100_000})]


def growth_markdown(rows, machine: dict) -> list[str]:
    loads = [r[k] for _, r in rows for k in ("load_before", "load_after")]
    out = [GROWTH_HEADING, "", "`python benchmarks/bench_reproduce.py --growth`: the whole command at other settings, "
           "one at a time from the defaults (DE on 3 of nlp_vs_de's 10 seeds, 360 crank angles, 20 000 people in the "
           "accommodation section); the constants set in the command's process before it runs.", "",
           _machine_line(machine) + f" Load average (1 min) at the starts and ends: {min(loads):.1f}-{max(loads):.1f}.",
           "", "| settings | wall (s) | CPU (s) | peak RSS (MB) | studies ahead, from the start (s) | "
           "accommodation section (s) |", "|---|---:|---:|---:|---:|---:|"]
    for label, r in rows:
        out.append(f"| {label} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['peak_rss_mb']:.0f} | "
                   f"{r['prefetch_s'] or 0.0:.1f} | {r['sections'].get('accommodation', 0.0):.1f} |")
    out.append("")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--code", action="append", default=[], metavar="NAME=TREE")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--growth", action="store_true")
    ap.add_argument("--first-run", action="store_true", help="each tree on an empty, then on a filled compile cache")
    ap.add_argument("--output", default=str(REPO / "BENCHMARKS.md"))
    args = ap.parse_args(argv)
    machine = machine_info()
    if args.growth:
        rows = [(label, run_job(REPO, extra, setup, expect=expect)) for label, extra, setup, expect in GROWTH]
        return publish(args.output, GROWTH_HEADING, growth_markdown(rows, machine))
    trees = dict(c.split("=", 1) for c in args.code) or {"this tree": str(REPO)}
    if args.first_run:
        return publish(args.output, FIRST_RUN_HEADING,
                       first_run_markdown(first_run_sitting(trees, args.rounds), machine, args.rounds))
    runs = {name: [] for name in trees}
    for _ in range(args.rounds):
        for name, tree in trees.items():
            runs[name].append(run_job(Path(tree).resolve()))
            time.sleep(2)
    return publish(args.output, HEADING, compare_markdown(runs, machine, args.rounds))


if __name__ == "__main__":
    sys.exit(main())
