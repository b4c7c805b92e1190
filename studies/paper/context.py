"""What a section of ``ankle-design reproduce`` gets and writes through: :class:`Section`
(a name, a title and the function), :class:`SectionContext` (the configuration, the output
directory, the shared computations, and the means to record tables, figures, files, text
and paper-versus-ours rows), and the studies started ahead on one pool of worker processes
(:func:`start_prefetch`, read back by :meth:`SectionContext.prefetched`).

A section is a function ``fn(ctx: SectionContext) -> None`` that writes its tables
(``ctx.table``), figures (``ctx.figure``) and other files (``ctx.file``), and fills
``ctx.summary`` with its headline numbers and ``ctx.compare`` with paper-versus-ours rows;
it looks like::

    def reproduce_section(ctx: SectionContext) -> None:
        seeds = ctx.config.active_seeds            # fewer with --quick
        ...                                         # solve, from solvers/
        ctx.table("nlp_vs_de", rows, {"solver": "Solver", "fun": "Objective (deg)"},
                  "caption, plain text", {"fun": ".4f"})
        ctx.figure("designs", "caption", lambda stem: figures.plot_designs(
            {"NLP": nlp_mm, "DE": de_mm}, stem, dpi=ctx.dpi))
        ctx.summary.update({"nlp_fun": ..., "de_fun": ...})   # headline numbers
        ctx.compare(rows)                           # optional paper-vs-ours rows
"""
from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from formulation.cycle import CycleAnalysis, analyze

from ..reporting import latex
from ..config import ReproduceConfig

TABLES_DIR = "tables"
FIGURES_DIR = "figures"
DATA_DIR = "data"


@dataclass(frozen=True)
class Section:
    """One named part of the job. ``fn`` is ``fn(ctx) -> None`` or ``"module:function"``."""

    name: str
    title: str
    fn: Callable | str

    def resolve(self) -> Callable:
        return self.fn if callable(self.fn) else resolve(self.fn)


def resolve(target: str) -> Callable:
    """The function ``"module:function"`` names (a section's, a prefetch's, a compile-ahead's)."""
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def claim_name(shared: dict, kind: str, name: str) -> None:
    """Reserve a table or figure name for the run; a second section using it is an error."""
    names = shared.setdefault(("names", kind), set())
    if name in names:
        raise ValueError(f"{kind} name {name!r} is already used by another section")
    names.add(name)


@dataclass
class SectionContext:
    """What a section function gets: the configuration, the output directory and the means
    to record outputs. Paths in records are relative to ``out_dir``."""

    name: str
    config: ReproduceConfig
    out_dir: Path
    shared: dict
    summary: dict = field(default_factory=dict)
    comparisons: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    files: list = field(default_factory=list)
    text: list = field(default_factory=list)
    items: list = field(default_factory=list)

    # -- shared computations
    def analysis(self) -> CycleAnalysis:
        """The configured design over the configured crank grid (computed once per run)."""
        key = ("analysis", self.config.grid_points)
        if key not in self.shared:
            self.shared[key] = analyze(self.config.design, points=self.config.grid_points)
        return self.shared[key]

    def _claim(self, kind: str, name: str) -> None:
        claim_name(self.shared, kind, name)

    def prefetched(self, study: str):
        """The :class:`studies.engine.Outcome` of ``study`` (its module's name) when
        :func:`studies.paper.job.reproduce` started it ahead on the shared pool
        (:func:`start_prefetch`), once it is done; None when it did not (the section runs
        the study itself)."""
        entry = self.shared.get(("prefetch", study))
        if entry is None:
            return None
        prefetch, index = entry
        outcome = prefetch.outcome(index)
        if isinstance(outcome, BaseException):
            raise outcome
        return outcome

    # -- outputs
    def paragraph(self, text: str) -> None:
        """A plain-text paragraph at the top of the section in the report."""
        self.text.append(text)

    def bullets(self, items: Sequence[str]) -> None:
        """Plain-text findings, typeset as a bulleted list after the paragraphs."""
        self.items.extend(items)

    def table(self, name: str, rows, columns, caption: str, float_formats=None, notes=(),
              column_widths=None) -> Path:
        """Write ``tables/<name>.tex`` (:func:`studies.reporting.latex.write_table`, label ``tab:<name>``)."""
        self._claim("table", name)
        rel = Path(TABLES_DIR) / f"{name}.tex"
        latex.write_table(rows, columns, self.out_dir / rel, caption, f"tab:{name}",
                          float_formats, notes=notes, column_widths=column_widths)
        self.tables.append({"name": name, "path": rel.as_posix(), "label": f"tab:{name}",
                            "caption": caption})
        return self.out_dir / rel

    def figure(self, name: str, caption: str, draw: Callable[[Path], list], width: float = 0.9) -> list[Path]:
        """Call ``draw(stem)`` (one of :mod:`studies.reporting.figures`, writing ``<stem>.png/.pdf``)
        with ``stem = figures/<name>`` and record the result; the PDF goes in the report."""
        self._claim("figure", name)
        stem = self.out_dir / FIGURES_DIR / name
        paths = [Path(p) for p in draw(stem)]
        rel = [p.relative_to(self.out_dir).as_posix() for p in paths]
        pdf = next((r for r in rel if r.endswith(".pdf")), None)
        if pdf is None:
            raise ValueError(f"figure {name!r}: the drawing function wrote no PDF ({rel})")
        self.figures.append({"name": name, "paths": rel, "include": pdf, "caption": caption,
                             "label": f"fig:{name}", "width": width})
        return paths

    def file(self, path, caption: str) -> None:
        """Record another output (GIF, CSV, JSON) that the report lists but does not typeset."""
        self.files.append({"path": Path(path).relative_to(self.out_dir).as_posix(), "caption": caption})

    def data_path(self, name: str) -> Path:
        path = self.out_dir / DATA_DIR / name
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def compare(self, rows: Sequence[dict]) -> list[dict]:
        """Record paper-versus-ours rows (:mod:`studies.paper.comparison`'s dicts)."""
        self.comparisons.extend(dict(r) for r in rows)
        return list(rows)

    @property
    def dpi(self) -> int:
        return self.config.dpi


class _Prefetch:
    """The heavy sections' studies, submitted at once to one executor; a section waits for
    its own study only (:meth:`outcome`), so it can be written while the others still run."""

    def __init__(self, batch, sections):
        self.batch = batch
        self.sections = list(sections)
        self._finished_s: dict[int, float] = {}

    def outcome(self, index: int):
        """The ``index``-th study's Outcome once its cases are done (raises a worker's error,
        for every section that waits)."""
        outcome = self.batch.outcome(index)
        if not isinstance(outcome, BaseException):
            self._finished_s[index] = outcome.wall_time_s
        return outcome

    @property
    def wall_time_s(self) -> float | None:
        """Seconds from the start until the last case of the studies waited for finished."""
        return max(self._finished_s.values(), default=None)


#: the prefetch's worker processes run this much nicer than this process, which meanwhile makes
#: the other sections' tables and figures: it keeps one core and they take the other, rather than
#: three processes sharing two cores while this one is the job's critical path (the records are
#: the same; BENCHMARKS.md, "The main job")
PREFETCH_NICE = 10


def start_prefetch(prefetch: Mapping[str, str], names: Sequence[str], config: ReproduceConfig, out_dir: Path,
                   shared: dict) -> _Prefetch | None:
    """Submit the studies of the sections ``names`` that are in ``prefetch`` (section name ->
    ``"module:function"`` giving ``(study module, config, records directory)``,
    :data:`studies.paper.job.PREFETCH`), on one executor, and note them in ``shared`` for
    :meth:`SectionContext.prefetched`; None when there are none or any of them would run in
    one process."""
    from .. import engine

    studies, sections = [], []
    for name in names:
        if name not in prefetch:
            continue
        try:
            studies.append(resolve(prefetch[name])(config, out_dir))
        except Exception:  # the section itself will run it, and fail there with the error
            return None
        sections.append(name)
    if not studies:
        return None
    executors = {s[1].executor for s in studies}
    if len(executors) != 1 or next(iter(executors)).kind == "serial":
        return None
    for _, _, data_dir in studies:
        Path(data_dir).mkdir(parents=True, exist_ok=True)
    executor = dataclasses.replace(next(iter(executors)), nice=PREFETCH_NICE)
    started = _Prefetch(engine.submit_many(studies, executor), sections)
    started.executor = executor.describe()
    for index, (study, _, _) in enumerate(studies):
        shared[("prefetch", study)] = (started, index)
    return started

