"""`ankle-design reproduce`: recompute the paper's results; write tables, figures, a report.

A study on the engine (:mod:`studies.engine`) whose cases are the report's sections:

* **plan** (:func:`plan`): one case per registered section, in order (:data:`SECTIONS`),
  optionally only the named ones;
* **solve_case**: each section is a function ``fn(ctx: SectionContext)``
  (:mod:`studies.paper.context`) that writes its tables, figures and other files and fills
  its summary and paper-versus-ours rows; its record is ``records/<name>.json`` with those
  and the sha256 of every file it wrote. A section that raises is an error record (with
  the traceback), never a crash of the whole job. The heavy sections' own studies start
  ahead on one pool (:data:`PREFETCH`) while the others run, and the NLP pieces of two
  sections of this process compile in the background from the start (:data:`COMPILE_AHEAD`);
* **records**: the engine's, reused by a rerun with the same settings (:func:`settings_key`:
  all of :class:`~studies.config.ReproduceConfig` but where the files go, whether the PDF
  is made and where the studies run) and the same code, and only while every file the
  record lists is unchanged on disk (:func:`stale_outputs`); ``--fresh`` runs every section;
* **report** (:func:`aggregate`, a pure function of the records): ``summary.json``, the
  scorecard table, ``report.tex`` and its PDF (:mod:`studies.reporting.report`).

Every file is written atomically, so an interrupted run (SIGKILL included) leaves whole
files, and a rerun overwrites the same names.

The paper's own sections are in :mod:`studies.paper.sections`; the studies' sections in
their modules. Adding a section: append to :data:`SECTIONS` a ``Section(name, title,
"module:function")`` (imported lazily, so a broken module fails only its own section). The
command line is :mod:`studies.paper.cli`.
"""
from __future__ import annotations

import sys
import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .. import engine
from ..config import ReproduceConfig, to_dict
from ..engine import RECORDS_DIR
from solvers.atomic import remove_partial_files
from ..engine.provenance import file_digest, settings_digest, versions
from ..reporting import latex
from ..reporting.report import CompileStatus, compile_report, write_report, write_summary
from .context import TABLES_DIR, Section, SectionContext, resolve, start_prefetch
from .sections import (kinematics_section, lengths_text, load_text, mechanism_section, prototype_section,
                       statics_section, stress_section)

STUDY = __name__

REPORT_TITLE = ("Reproduction of the crank-rocker ankle-rehabilitation device: "
                "the paper's results recomputed")


#: The job, in report order. Add a line here for a new section.
SECTIONS: list[Section] = [
    Section("kinematics", "Kinematics against the paper (section 5, Figure 10)", kinematics_section),
    Section("mechanism", "The mechanism over one cycle (Figure 9)", mechanism_section),
    Section("statics", "Input torque and singularity (Figures 6 and 7)", statics_section),
    Section("stress", "Link stresses (Table 1)", stress_section),
    Section("prototype", "The prototype (Table 2)", prototype_section),
    Section("tube_sizing", "Tube sizing, the second stage (eqs 32-33)", "studies.paper.tube_stage:reproduce_section"),
    Section("nlp_vs_de", "The NLP against differential evolution", "studies.compare:reproduce_section"),
    Section("robustness", "Robustness: how reliably each solver reaches a verified optimum",
            "studies.paper.shared_runs:robustness_section"),
    Section("tolerance", "Tolerances: sensitivities, Monte Carlo and the prototype's 84 deg",
            "studies.tolerance.outputs:reproduce_section"),
    Section("patients", "Patients: who can use the device", "studies.patients:reproduce_section"),
    Section("classical", "The classical crank-rocker problem: swing and time ratio",
            "studies.classical:reproduce_section"),
    Section("build", "From the optimum to parts: the build pack", "studies.build.section:reproduce_section"),
    Section("accommodation", "Accommodation: who in a population the device fits", "studies.accommodation.section:reproduce_section"),
    Section("tradeoff", "Trade-offs: Pareto fronts and the paper's device against them", "studies.tradeoff.section:reproduce_section"),
]


#: Sections whose studies (on :mod:`studies.engine`) :func:`reproduce` starts ahead, all on
#: one pool of worker processes, their cases balanced together, while the other sections run
#: in this process: section name -> ``"module:function"`` giving ``(study module, config,
#: records directory)`` for a ReproduceConfig and an output directory (the section itself
#: then reads the outcome, :meth:`~studies.paper.context.SectionContext.prefetched`). Only
#: when every such study runs on more than one process (not under --quick); the records are
#: the same either way.
PREFETCH = {"nlp_vs_de": "studies.compare:reproduce_study",
            "robustness": "studies.paper.shared_runs:robustness_study",
            "classical": "studies.classical:reproduce_study"}


#: Sections run in this process whose NLP pieces :func:`reproduce` starts compiling in the
#: background at its start (:func:`solvers.compiled.compile_structure_ahead`), while the sections
#: before them, which solve no NLP, run: section name -> ``"module:function"`` giving
#: ``[(ProblemConfig, multi_setting)]`` for a ReproduceConfig. Only a first run (an empty cache)
#: compiles anything; the numbers are the same either way.
COMPILE_AHEAD = {"patients": "studies.patients.section:compiled_structures",
                 "tradeoff": "studies.tradeoff.section:compiled_structures"}


def compile_ahead(names: Sequence[str], config: ReproduceConfig) -> list:
    """Queue the background compiles of the pieces of the sections ``names`` that are in
    :data:`COMPILE_AHEAD`; returns their futures. A section whose structures cannot be listed
    compiles its own when it runs (and fails there if it must)."""
    from solvers.compiled import compile_structure_ahead

    futures = []
    for name in names:
        if name in COMPILE_AHEAD:
            try:
                structures = resolve(COMPILE_AHEAD[name])(config)
            except Exception:
                continue
            for problem, multi_setting in structures:
                futures += compile_structure_ahead(problem, multi_setting)
    return futures


# --- the study: plan -> solve_case -> records -> aggregate -------------------------------------------

@dataclass(frozen=True)
class SectionCase:
    section: str

    @property
    def name(self) -> str:
        return self.section


@dataclass(frozen=True)
class JobConfig:
    """What the engine runs: the job's configuration, the sections asked for, those that
    run last (the prefetched ones, whose studies are still running) and the token that ties
    this process's shared computations to one run."""

    config: ReproduceConfig
    only: tuple | None = None
    run_last: tuple = ()
    run_token: str = ""


def sections_to_run(only: Sequence[str] | None = None) -> list[Section]:
    """The sections to run, in order; ``only`` keeps the named ones (unknown names are errors)."""
    sections = list(SECTIONS)
    if only:
        names = [s.name for s in sections]
        unknown = [n for n in only if n not in names]
        if unknown:
            raise ValueError(f"--only {' '.join(unknown)}: no such section; sections are "
                             f"{', '.join(names)}")
        sections = [s for s in sections if s.name in only]
    return sections


def plan(job: JobConfig) -> list[SectionCase]:
    sections = sections_to_run(job.only)
    sections.sort(key=lambda s: s.name in job.run_last)
    return [SectionCase(s.name) for s in sections]


#: Settings that change where the outputs go, whether the PDF is compiled and where the
#: studies run, not what a section writes: a change of these alone keeps the finished sections.
NOT_IN_SETTINGS_KEY = ("out_dir", "compile_pdf", "jobs", "scheduler")
#: JobConfig's own fields, none in the key: they pick and order the sections and tie this
#: process's shared computations to one run; the key is its ``config``'s.
JOB_FIELDS_NOT_IN_KEY = ("only", "run_last", "run_token")


def settings_key(job: JobConfig) -> str:
    """sha256 (16 hex digits) of the settings a section's outputs depend on."""
    return settings_digest({k: v for k, v in to_dict(job.config).items() if k not in NOT_IN_SETTINGS_KEY})


def output_paths(result: dict) -> list[str]:
    """Every file a section's result lists, relative to the output directory."""
    return [*(t["path"] for t in result["tables"]), *(p for f in result["figures"] for p in f["paths"]),
            *(f["path"] for f in result["files"])]


def _section(name: str) -> Section:
    return next(s for s in SECTIONS if s.name == name)


def solve_case(case: SectionCase, job: JobConfig, cache: dict) -> dict:
    """Run one section into the output directory; its result lists what it wrote, with the
    sha256 of each file, taken after every file is whole on disk."""
    section = _section(case.section)
    out_dir = Path(job.config.out_dir)
    ctx = SectionContext(section.name, job.config, out_dir, cache.setdefault(("run", job.run_token), {}))
    section.resolve()(ctx)
    result = {"section": section.name, "title": section.title, "summary": ctx.summary,
              "paper_vs_ours": ctx.comparisons, "text": ctx.text, "items": ctx.items, "tables": ctx.tables,
              "figures": ctx.figures, "files": ctx.files}
    result["outputs"] = {rel: file_digest(out_dir / rel) for rel in output_paths(result)}
    return result


def stale_outputs(record: dict, out_dir) -> str | None:
    """Why a finished section's record no longer describes the files on disk (a listed file
    missing or changed, the digests not recorded), or None when it still does: the engine
    reuses a record only then."""
    result = record.get("result") or {}
    digests = result.get("outputs")
    try:
        listed = output_paths(result)
    except (KeyError, TypeError):
        return "record without its outputs"
    if not isinstance(digests, dict) or sorted(digests) != sorted(listed):
        return "outputs not recorded"
    for rel, digest in digests.items():
        path = Path(out_dir) / rel
        if not path.is_file() or file_digest(path) != digest:
            return f"{rel} missing or changed"
    return None


def section_record(record: dict) -> dict:
    """What the report and the summary read of one section's engine record: its result,
    or for a section that raised, its error and no outputs."""
    case = record["case"]["section"]
    if record["status"] == "ok":
        return {**record["result"], "status": "ok", "error": None, "traceback": None,
                "wall_time_s": record["wall_time_s"]}
    return {"section": case, "title": _section(case).title, "status": "failed", "error": record["error"],
            "traceback": record["traceback"], "wall_time_s": record["wall_time_s"], "summary": {},
            "paper_vs_ours": [], "text": [], "items": [], "tables": [], "figures": [], "files": []}


def scorecard_rows(records: Sequence[dict]) -> list[dict]:
    """Per section: how many paper-versus-ours rows reproduce. Pure."""
    rows = []
    for rec in records:
        comps = rec.get("paper_vs_ours", [])
        if comps:
            rows.append({"section": rec["title"], "rows": len(comps),
                         "reproduced": sum(bool(c["reproduced"]) for c in comps)})
    if rows:
        rows.append({"section": "all", "rows": sum(r["rows"] for r in rows),
                     "reproduced": sum(r["reproduced"] for r in rows)})
    return rows


def section_records(records: Sequence[dict], job: JobConfig) -> list[dict]:
    """The engine's records of ``job``'s sections as the report reads them
    (:func:`section_record`), in the report's order (:func:`sections_to_run`)."""
    by_name = {r["name"]: section_record(r) for r in records}
    return [by_name[s.name] for s in sections_to_run(job.only)]


def aggregate(records: Sequence[dict], job: JobConfig) -> dict:
    """``summary.json``'s content from the engine's records of the sections. Pure (no I/O).
    Its ``wall_time_s``, the whole job's, is in no record: None here, set by :func:`reproduce`."""
    config, records = job.config, section_records(records, job)
    files = []
    for rec in records:
        files += [t["path"] for t in rec["tables"]]
        files += [p for f in rec["figures"] for p in f["paths"]]
        files += [f["path"] for f in rec["files"]]
    return {
        "tool": "ankle-design reproduce",
        "quick": config.quick,
        "wall_time_s": None,
        "status": "ok" if all(r["status"] == "ok" for r in records) else "failed",
        "headline": {r["section"]: r["summary"] for r in records},
        "sections": {r["section"]: {"title": r["title"], "status": r["status"], "error": r["error"],
                                    "wall_time_s": r["wall_time_s"]} for r in records},
        "paper_vs_ours": [{"section": r["section"], **c} for r in records for c in r["paper_vs_ours"]],
        "scorecard": scorecard_rows(records),
        "files": files,
        "config": to_dict(config),
        "versions": versions(),
    }


def _scorecard_record(records, out_dir: Path) -> dict:
    """The report's opening section: the scorecard table."""
    tables = []
    rows = scorecard_rows(records)
    if rows:
        rel = Path(TABLES_DIR) / "scorecard.tex"
        latex.write_table(rows, [("section", "Section"), ("rows", "Comparisons"),
                                 ("reproduced", "Reproduced")], out_dir / rel,
                          "How many of the paper's numbers this run reproduces, per section; "
                          "each section's table gives the numbers, the tolerance and the reading.",
                          "tab:scorecard")
        tables.append({"name": "scorecard", "path": rel.as_posix(), "label": "tab:scorecard"})
    return {"title": "Scorecard", "status": "ok", "text": [], "tables": tables,
            "figures": [], "files": []}


def reproduce(config: ReproduceConfig, *, only: Sequence[str] | None = None,
              progress: bool = True, resume: bool = True) -> dict:
    """The whole job; returns the summary (also written to ``summary.json``). With
    ``resume``, finished sections of an earlier run into the same directory are reused;
    ``summary["sections"][name]["reused"]`` says which."""
    out_dir = Path(config.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_partial_files(out_dir)
    sections = sections_to_run(only)
    if not resume:
        for s in sections:
            (out_dir / RECORDS_DIR / f"{s.name}.json").unlink(missing_ok=True)
    token = uuid.uuid4().hex
    cache = engine.process_cache(STUDY)
    shared = cache.setdefault(("run", token), {})
    start = time.perf_counter()
    stale = {s.name for s in sections if not _reusable(out_dir, s.name, config)}
    # the heavy sections' studies start now, on the worker processes, and those sections run
    # last, so this process makes the others' figures and tables meanwhile
    prefetch = start_prefetch(PREFETCH, [s.name for s in sections if s.name in stale], config, out_dir, shared)
    compile_ahead([s.name for s in sections if s.name in stale], config)
    job = JobConfig(config, tuple(only) if only else None, tuple(PREFETCH) if prefetch is not None else (), token)
    try:
        outcome = engine.run(STUDY, job, out_dir, engine.Executor(jobs=1), progress=progress)
    finally:
        if prefetch is not None:
            prefetch.batch.cancel()  # nothing left to wait for, or an interruption
        cache.pop(("run", token), None)
    records = section_records(outcome.records, job)
    opening = _scorecard_record(records, out_dir)
    design = config.design
    preface = [
        f"Design: {lengths_text(design.lengths.as_mm())} (ground, crank, coupler, rocker); "
        f"{load_text(design)}; {config.grid_points} crank angles for the figures"
        + (" (quick run)" if config.quick else "") + ".",
        "Generated by ankle-design reproduce; every number is recomputed from the model in "
        "formulation/ and compared with the paper's printed values (formulation/paper_values.py).",
    ]
    tex = write_report(out_dir, [opening, *records], title=REPORT_TITLE, preface=preface)
    if config.compile_pdf:
        if progress:
            print("reproduce: compiling report.tex with pdflatex ...", file=sys.stderr)
        status = compile_report(tex)
    else:
        status = CompileStatus("skipped", "PDF not requested (compile_pdf = false or --no-pdf)")
    summary = aggregate(outcome.records, job)
    summary["wall_time_s"] = time.perf_counter() - start
    for name, sec in summary["sections"].items():
        sec["reused"] = name in outcome.reused_names
    summary["files"] = [*(t["path"] for t in opening["tables"]), *summary["files"], "report.tex",
                        *([status.pdf] if status.pdf else []), "summary.json",
                        *(f"{RECORDS_DIR}/{r['section']}.json" for r in records)]
    summary["report"] = {"tex": "report.tex", **status.as_dict()}
    if prefetch is not None:  # those sections' own wall times are only their tables and figures
        summary["prefetch"] = {"sections": prefetch.sections, "executor": prefetch.executor,
                               "wall_time_s": prefetch.wall_time_s}
    if not status.ok:
        summary["status"] = "failed"
    write_summary(out_dir / "summary.json", summary)
    return summary


def _reusable(out_dir: Path, name: str, config: ReproduceConfig) -> bool:
    """Whether a rerun will reuse the section's record (the engine's test and
    :func:`stale_outputs`): a section that will be reused needs no prefetched study."""
    record = engine.load_record(out_dir / RECORDS_DIR / f"{name}.json")
    job = JobConfig(config)
    return (engine.is_finished(record, SectionCase(name), settings_key(job), engine.code_version(STUDY))
            and stale_outputs(record, out_dir) is None)
