"""`ankle-design reproduce`: recompute the paper's results; write tables, figures, a report.

Built as plan -> run -> records -> report:

* **plan** (:func:`plan`): the registered sections, in order (:data:`SECTIONS`), optionally
  filtered by name;
* **run** (:func:`run_section`): each section is a function ``fn(ctx: SectionContext)`` that
  writes its tables (``ctx.table``), figures (``ctx.figure``) and other files
  (``ctx.file``), and fills ``ctx.summary`` with its headline numbers and ``ctx.compare``
  with paper-versus-ours rows. A section that raises becomes a failed record (with the
  error), never a crash of the whole job;
* **records**: one JSON record per section in ``records/<name>.json`` (its outputs,
  summary, wall time, config and versions);
* **report** (:func:`aggregate`, a pure function of the records): ``summary.json``, the
  scorecard table, ``report.tex`` and its PDF (:mod:`studies.report`).

Every file is written atomically, so an interrupted run leaves whole files, and a rerun
overwrites the same names.

**Resume.** A rerun into the same output directory reuses a section instead of running it
again when its record (:func:`reusable`) says status ``ok``, carries the same
configuration key (:func:`config_key`: the whole :class:`ReproduceConfig` but ``out_dir``
and ``compile_pdf``, which change where the files go and whether the PDF is made, not what
a section writes) and the same code version (:func:`studies.provenance.code_version`, a
digest of every source file of the three packages), and every output it lists still has
the sha256 recorded when it was written. Anything else (no record, a record that does not
parse, a failed section, other settings, other code, a missing or changed output) runs
the section again. The report, ``summary.json`` and the PDF are always made anew from the
records. ``--fresh`` (``resume=False``) runs every section. A run killed at any point
(SIGKILL included) leaves only whole files and the temporary files of the writes it
interrupted, which the next run deletes first.

Adding a section (the NLP, the DE comparison, later studies): append to :data:`SECTIONS`
a ``Section(name, title, "module:function")`` (imported lazily, so a broken module fails
only its own section), or call :func:`register_section` from code. Hooks still to be
filled are listed in :data:`HOOKS`; the report and ``summary.json`` list those not yet
registered. A section looks like::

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

import argparse
import dataclasses
import importlib
import json
import math
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from formulation.cycle import CycleAnalysis, analyze
from formulation.grashof import require_crank_rocker
from formulation.kinematics import dead_centre_crank_angles, paper_form
from formulation.loop_closure import solve_loop_closure
from formulation.problem import MAX_POINTS
from formulation.singularity import eigenvalues
from formulation.stress import LINKS

from . import figures, latex, paper_values, reproduction
from .atomic import remove_partial_files, write_text
from .config import ReproduceConfig, load_config, to_dict
from .engine import load_record
from .provenance import code_version, file_digest, settings_digest, versions
from .report import CompileStatus, compile_report, jsonable, write_report, write_summary
from .validate import check_count, naming, prepare_out_dir

TABLES_DIR = "tables"
FIGURES_DIR = "figures"
DATA_DIR = "data"
RECORDS_DIR = "records"
REPORT_TITLE = ("Reproduction of the crank-rocker ankle-rehabilitation device: "
                "the paper's results recomputed")


# --- the section registry ----------------------------------------------------------------------

@dataclass(frozen=True)
class Section:
    """One named part of the job. ``fn`` is ``fn(ctx) -> None`` or ``"module:function"``."""

    name: str
    title: str
    fn: Callable | str

    def resolve(self) -> Callable:
        if callable(self.fn):
            return self.fn
        module, _, attr = self.fn.partition(":")
        return getattr(importlib.import_module(module), attr)


#: Sections still to be filled by other parts of the project: name -> what it should write.
HOOKS = {
    "section_sizing": "the second stage (eqs 32-33): least-mass tube for the paper's lengths, "
                      "rounded up to the catalogue; a table tables/section_sizing.tex",
    "nlp_vs_de": "our NLP (IPOPT) against the paper's DE over the seeds: a table "
                 "tables/nlp_vs_de.tex and the designs side by side, figures/designs "
                 "(studies.figures.plot_designs)",
}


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
        :func:`reproduce` started it ahead on the shared pool (:data:`PREFETCH`), once it is
        done; None when it did not (the section runs the study itself)."""
        entry = self.shared.get(("prefetch", study))
        if entry is None:
            return None
        batch, index = entry
        outcome = batch.result()[index]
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
        """Write ``tables/<name>.tex`` (:func:`studies.latex.write_table`, label ``tab:<name>``)."""
        self._claim("table", name)
        rel = Path(TABLES_DIR) / f"{name}.tex"
        latex.write_table(rows, columns, self.out_dir / rel, caption, f"tab:{name}",
                          float_formats, notes=notes, column_widths=column_widths)
        self.tables.append({"name": name, "path": rel.as_posix(), "label": f"tab:{name}",
                            "caption": caption})
        return self.out_dir / rel

    def figure(self, name: str, caption: str, draw: Callable[[Path], list], width: float = 0.9) -> list[Path]:
        """Call ``draw(stem)`` (one of :mod:`studies.figures`, writing ``<stem>.png/.pdf``)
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
        """Record paper-versus-ours rows (:mod:`studies.reproduction`'s dicts)."""
        self.comparisons.extend(dict(r) for r in rows)
        return list(rows)

    @property
    def dpi(self) -> int:
        return self.config.dpi


# --- tables of paper-versus-ours rows ------------------------------------------------------------

COMPARISON_COLUMNS = [("quantity", "Quantity"), ("paper", "Paper"), ("ours", "Ours"),
                      ("unit", "Unit"), ("reproduced", "Reproduced"), ("ref", "Note")]
_COUNT_UNITS = ("rows", "")


def _paper_format(value, row) -> str | None:
    """The paper's numbers at the precision it prints (0.01), counts as whole numbers."""
    return ".0f" if row["unit"] in _COUNT_UNITS and float(value).is_integer() else ".2f"


def _ours_format(value, row) -> str | None:
    """Ours with two more digits than the paper prints, counts as whole numbers."""
    return ".0f" if row["unit"] in _COUNT_UNITS and float(value).is_integer() else ".4f"


#: A text cell longer than this moves to the row's note, so the table keeps its width.
LONG_CELL = 18


def comparison_table(ctx: SectionContext, name: str, rows: Sequence[dict], caption: str) -> Path:
    """A paper-versus-ours table; each row's note (and any long text cell) becomes a
    lettered note under the table."""
    ctx.compare(rows)
    notes, cells = [], []
    for row in rows:
        row, moved = dict(row), []
        for key in ("paper", "ours"):
            if isinstance(row[key], str) and len(row[key]) > LONG_CELL:
                moved.append(f"{key}: {row[key]}")
                row[key] = "see note"
        note = "; ".join([*moved, *([row["note"]] if row.get("note") else [])])
        ref = ""
        if note:
            if note not in notes:
                notes.append(note)
            ref = _letter(notes.index(note))
        cells.append({**row, "ref": ref})
    return ctx.table(name, cells, COMPARISON_COLUMNS, caption,
                     {"paper": _paper_format, "ours": _ours_format},
                     notes=[f"({_letter(i)}) {n}" for i, n in enumerate(notes)],
                     column_widths={"quantity": "0.45\\linewidth"})


def _letter(i: int) -> str:
    return chr(ord("a") + i) if i < 26 else f"n{i + 1}"


def _lengths_text(mm) -> str:
    return " / ".join(f"{v:g}" for v in mm) + " mm"


def _load_text(design) -> str:
    ld = design.load
    return (f"F_E = {ld.force_n:.2f} N at r_E = {1000 * ld.arm_m:g} mm from O4 along the rocker, "
            f"direction {ld.direction_deg:g}° from +X (−90° = down, a weight)")


def _wrap_deg(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


# --- the sections implemented here -----------------------------------------------------------------

def kinematics_section(ctx: SectionContext) -> None:
    """Rocker range and extremes against section 5 (0.39 %); Fig. 10; transmission angle."""
    cfg, design = ctx.config, ctx.config.design
    mm, r = design.lengths.as_mm(), design.lengths.as_array()
    a = ctx.analysis()
    theta2 = np.radians(a.theta2_deg)
    eqs_deg = np.degrees(np.mod(paper_form(*r, theta2)["theta4"], 2 * np.pi))
    loop_deg = np.degrees(np.mod(solve_loop_closure(*r, theta2)[1], 2 * np.pi))
    loop_diff = float(np.max(np.abs(_wrap_deg(eqs_deg - loop_deg))))
    comparison_table(ctx, "kinematics", reproduction.kinematic_rows(mm),
                     f"Rocker output of the design {_lengths_text(mm)} against the paper "
                     "(section 5): range between the dead centres, extremes in both angle "
                     "conventions, and the range error against the 80° target.")
    proto = np.array([row[1:] for row in paper_values.TABLE2_ROWS])
    flex, ext, diff = proto.T
    measured = {"max. extension": (float(ext.mean()), float(ext.std(ddof=1))),
                "max. flexion": (float(flex.mean()), float(flex.std(ddof=1)))}
    lo, hi = a.rocker_extremes_deg
    ctx.figure("rocker_angle",
               "Rocker angle θ4 over the crank cycle (the paper's Fig. 10): eqs 8–9 (line) "
               "against the independent loop-closure solution (circles; lower panel: their "
               f"difference, at most {loop_diff:.1e}°), with the closed-form dead centres "
               f"{lo:.2f}° and {hi:.2f}° dotted. Shaded: the prototype's max. extension and max. "
               "flexion over the 18 turns of Table 2 (mean ± std). The goniometer's angle zero "
               "is not the model's (its levels sit "
               f"{measured['max. extension'][0] - lo:+.2f}° and "
               f"{measured['max. flexion'][0] - hi:+.2f}° from the dead centres), so compare "
               f"the swing ({diff.mean():.2f} ± {diff.std(ddof=1):.2f}° measured against "
               f"{a.rocker_range_deg:.2f}° modelled), not the levels.",
               lambda stem: figures.plot_rocker_angle(a.theta2_deg, eqs_deg, loop_deg, stem,
                                                      measured=measured, extremes_deg=(lo, hi),
                                                      dpi=ctx.dpi))
    limits = (cfg.transmission_min_deg, cfg.transmission_max_deg)
    g_lo, g_hi = a.transmission_angle_extremes_deg
    ctx.figure("transmission_angle",
               f"Transmission angle γ over the crank cycle (eq 5), {g_lo:.2f}° to {g_hi:.2f}° "
               f"(closed form, at θ2 = 0° and 180°); shaded: outside the limits "
               f"{limits[0]:g}°–{limits[1]:g}°.",
               lambda stem: figures.plot_transmission_angle(a.theta2_deg, a.gamma_deg, stem,
                                                            limits_deg=limits, dpi=ctx.dpi))
    csv = ctx.data_path("cycle.csv")
    columns = {"theta2_deg": a.theta2_deg, "theta3_deg": a.theta3_deg, "theta4_deg": a.theta4_deg,
               "theta4_loop_closure_deg": loop_deg, "gamma_deg": a.gamma_deg,
               "input_torque_nm": a.input_torque_nm, "hand_torque_nm": a.hand_torque_nm,
               **{f"stress_{k}_mpa": v / 1e6 for k, v in a.stress_pa.items()},
               "eigen_margin": a.eigen_margin, "jacobian_margin": a.jacobian_margin}
    lines = [",".join(columns)] + [",".join(f"{float(v):.10g}" for v in vals)
                                   for vals in zip(*columns.values())]
    write_text(csv, "\n".join(lines) + "\n")
    ctx.file(csv, f"the design over {cfg.grid_points} crank angles, one row per angle (CSV)")
    target = paper_values.TARGET_RANGE_DEG
    ctx.summary.update({
        "lengths_mm": mm,
        "points": cfg.grid_points,
        "grashof": a.grashof,
        "rocker_range_deg": a.rocker_range_deg,
        "rocker_extremes_deg": list(a.rocker_extremes_deg),
        "rocker_extremes_interior_deg": list(a.rocker_extremes_interior_deg),
        "range_error_vs_target_pct": 100.0 * abs(a.rocker_range_deg - target) / target,
        "target_range_deg": target,
        "transmission_angle_extremes_deg": list(a.transmission_angle_extremes_deg),
        "loop_closure_max_abs_diff_deg": loop_diff,
    })


def mechanism_section(ctx: SectionContext) -> None:
    """The linkage at several crank angles (Fig. 9) and an animation of one turn."""
    cfg = ctx.config
    mm = cfg.design.lengths.as_mm()
    angles = list(cfg.snapshot_crank_deg)
    ctx.figure("mechanism_poses",
               f"The linkage {_lengths_text(mm)} at crank angles "
               f"{', '.join(f'{v:g}' for v in angles)}° (the paper's Fig. 9 sequence), to scale, "
               "with the crank-pin circle and the rocker-pin arc.",
               lambda stem: figures.plot_mechanism_poses(mm, angles, stem, dpi=ctx.dpi), width=1.0)
    gif = ctx.out_dir / FIGURES_DIR / "mechanism_cycle.gif"
    figures.animate_cycle(mm, gif, frames=cfg.frames, fps=cfg.animation_fps)
    ctx.file(gif, f"one crank turn, {cfg.frames} frames at {cfg.animation_fps} frames/s (GIF)")
    ext, fold = (math.degrees(float(v)) for v in dead_centre_crank_angles(*cfg.design.lengths.as_array()))
    ctx.summary.update({"dead_centre_crank_deg": [ext, fold], "animation_frames": cfg.frames,
                        "snapshot_crank_deg": angles})


def statics_section(ctx: SectionContext) -> None:
    """Input torque (Fig. 6, 3.82 N m) and the eigenvalues of G (Fig. 7)."""
    cfg, design = ctx.config, ctx.config.design
    mm = design.lengths.as_mm()
    a = ctx.analysis()
    points = cfg.comparison_grid_points
    comparison_table(ctx, "statics_singularity",
                     reproduction.torque_rows(mm, points) + reproduction.eigenvalue_rows(mm, points),
                     "Input torque and singularity against the paper (section 4, Figures 6 and 7). "
                     "The paper gives neither the load F_E nor its arm r_E: the rows state the "
                     f"loads used; maxima over {points} crank angles.")
    ratio = design.drive.ratio
    ctx.figure("input_torque",
               f"Input torque T on the crank over the cycle (the paper's Fig. 6) under "
               f"{_load_text(design)}; dashed: the torque at the hand through the "
               f"{design.drive.hand_teeth}:{design.drive.crank_teeth} chain drive (× {ratio:.3f}). "
               f"Max |T| = {a.max_input_torque_nm:.3f} N·m on the crank, "
               f"{a.max_hand_torque_nm:.3f} N·m at the hand; dotted: the paper's 3.82 N·m.",
               lambda stem: figures.plot_input_torque(
                   a.theta2_deg, a.input_torque_nm, stem, hand_torque_nm=a.hand_torque_nm,
                   reference_nm={"paper, max": paper_values.MAX_TORQUE_NM}, dpi=ctx.dpi))
    ev = eigenvalues(np.radians(a.theta2_deg), np.radians(a.theta3_deg), np.radians(a.theta4_deg))
    varying = np.flatnonzero(np.ptp(ev, axis=0) > reproduction.VARYING_TOL)
    ctx.figure("eigenvalues",
               "Eigenvalues of the geometric matrix G (eq 22) over the crank cycle (the paper's "
               f"Fig. 7). {varying.size} vary, numbered here in ascending order (the paper's "
               "1st and 7th are its solver's order); the smallest varying one stays at or above "
               f"{ev[:, varying].min():.4f}, so the linkage meets no singularity." if varying.size else
               "Eigenvalues of the geometric matrix G (eq 22) over the crank cycle; none varies.",
               lambda stem: figures.plot_eigenvalues(a.theta2_deg, ev, stem,
                                                     varying_tol=reproduction.VARYING_TOL, dpi=ctx.dpi))
    ld = design.load
    ctx.summary.update({
        "points": cfg.grid_points,
        "load": {"force_n": ld.force_n, "arm_mm": 1000 * ld.arm_m, "direction_deg": ld.direction_deg},
        "max_input_torque_nm": a.max_input_torque_nm,
        "max_hand_torque_nm": a.max_hand_torque_nm,
        "paper_max_torque_nm": paper_values.MAX_TORQUE_NM,
        "varying_eigenvalue_count": int(varying.size),
        "min_varying_eigenvalue": float(ev[:, varying].min()) if varying.size else None,
        "min_eigen_margin": float(np.min(a.eigen_margin)),
        "min_jacobian_margin": float(np.min(a.jacobian_margin)),
    })


def _section_text(section) -> str:
    return (f"{1000 * section.width_m:.1f} × {1000 * section.height_m:.1f} × "
            f"{1000 * section.wall_m:.1f} mm")


def stress_section(ctx: SectionContext) -> None:
    """Table 1: max stress per link under stated loads and readings, and the section."""
    cfg, design = ctx.config, ctx.config.design
    mm = design.lengths.as_mm()
    points = cfg.comparison_grid_points
    a = ctx.analysis()
    paper_section = reproduction.paper_section()
    cases = reproduction.table1_cases(None, mm, points)
    tol = reproduction.PRINTED_TOL
    paper = paper_values.TABLE1_STRESS_MPA
    reading_names = {"eq14": "eq 14", "eq16": "eqs 14–16", "beam": "beam"}
    weights = {"leg weight": reproduction.leg_weight_n(), "body weight": reproduction.body_weight_n()}

    def load_name(case) -> str:
        if case["fitted"]:
            return "fitted to Table 1"
        return next((n for n, w in weights.items() if math.isclose(case["force_n"], w)), "stated")

    def within(stress) -> str:
        return f"{sum(abs(stress[k] - paper[k]) <= tol for k in LINKS)}/4"

    def rms_pct(stress) -> float:
        return 100.0 * float(np.sqrt(np.mean([(stress[k] / paper[k] - 1.0) ** 2 for k in LINKS])))

    rows = [{"load": "paper, Table 1", "force": None, "arm": None, "reading": "--", **paper,
             "rms": None, "torque": paper_values.MAX_TORQUE_NM, "cells": None}]
    for c in cases:
        rows.append({"load": load_name(c), "force": c["force_n"], "arm": c["arm_mm"],
                     "reading": reading_names[c["reading"]], **c["stress_mpa"],
                     "rms": rms_pct(c["stress_mpa"]), "torque": c["max_crank_torque_nm"],
                     "cells": within(c["stress_mpa"])})
    ours = {k: v / 1e6 for k, v in a.max_stress_pa().items()}
    rows.append({"load": "this run's design", "force": design.load.force_n,
                 "arm": 1000 * design.load.arm_m, "reading": "beam", **ours, "rms": rms_pct(ours),
                 "torque": a.max_input_torque_nm, "cells": within(ours)})
    ctx.compare(reproduction.table1_rows(None, mm, points))
    columns = [("load", "Load"), ("force", "F_E (N)"), ("arm", "r_E (mm)"), ("reading", "Reading"),
               *((k, f"r{i} (MPa)") for i, k in enumerate(LINKS, start=1)),
               ("rms", "RMS rel. error (%)"), ("torque", "max |T| (N m)"),
               ("cells", f"within ±{tol:g} MPa")]
    same = design.section == paper_section
    ctx.table("table1", rows, columns,
              f"Maximum link stress over the crank cycle (the paper's Table 1) for "
              f"{_lengths_text(mm)} in the paper's section, the 1/2″ × 1″ × 2 mm aluminium tube "
              f"({_section_text(paper_section)}), {design.material.strength_pa / 1e6:g} MPa, "
              f"safety factor {design.safety_factor:g} (allowable "
              f"{design.allowable_stress_pa / 1e6:.0f} MPa). The paper states neither the load "
              "F_E (vertical, down) nor its arm r_E from O4: each row states its load and "
              "reading; the fitted rows fit F_E and r_E to Table 1 by relative least squares.",
              {"force": ".2f", "arm": ".2f", **{k: ".3f" for k in LINKS}, "rms": ".1f",
               "torque": ".3f"},
              notes=["Readings: eq 14 = sigma_N of the printed eq 14 evaluated in N and mm; "
                     "eqs 14–16 = sigma_N + sigma_B as printed (eq 15 has no arm, so its term is "
                     "not a stress); beam = |N|/A + |M| c/I with M a force times an arm "
                     "(docs/MODEL.md). r1 ground, r2 crank, r3 coupler, r4 rocker.",
                     f"Section: area A = {paper_section.area_m2 * 1e6:.2f} mm², second moment "
                     f"I = {paper_section.second_moment_m4 * 1e12:.0f} mm⁴"
                     + ("." if same else f"; the last row uses this run's section "
                        f"{_section_text(design.section)}, A = {design.section.area_m2 * 1e6:.2f} mm²."),
                     f"Maxima over {points} crank angles ({cfg.grid_points} for the last row)."])
    strength = design.material.strength_pa / 1e6
    fits = {c["reading"]: {"force_n": c["force_n"], "arm_mm": c["arm_mm"],
                           "rms_relative_error": c["rms_relative_error"]}
            for c in cases if c["fitted"]}
    ctx.summary.update({
        "points": cfg.grid_points,
        "max_stress_mpa": ours,
        "allowable_stress_mpa": design.allowable_stress_pa / 1e6,
        "min_factor_of_safety": strength / max(ours.values()),
        "paper_stress_mpa": dict(paper_values.TABLE1_STRESS_MPA),
        "best_fit_loads": fits,
        "comparison_points": points,
    })


def prototype_section(ctx: SectionContext) -> None:
    """Table 2's 18 turns, mean ± std, and the 5.41 % against the model's range."""
    mm = ctx.config.design.lengths.as_mm()
    a = ctx.analysis()
    data = np.array([row[1:] for row in paper_values.TABLE2_ROWS])
    flex, ext, diff = data.T
    rows = [{"measure": str(int(m)), "flexion": f, "extension": e, "difference": d,
             "recomputed": f - e} for m, f, e, d in paper_values.TABLE2_ROWS]
    rows.append({"measure": "mean", "flexion": flex.mean(), "extension": ext.mean(),
                 "difference": diff.mean(), "recomputed": (flex - ext).mean()})
    rows.append({"measure": "std (n − 1)", "flexion": flex.std(ddof=1), "extension": ext.std(ddof=1),
                 "difference": diff.std(ddof=1), "recomputed": (flex - ext).std(ddof=1)})
    ctx.table("table2", rows,
              [("measure", "Measure"), ("flexion", "Max. flexion (°)"),
               ("extension", "Max. extension (°)"), ("difference", "Difference (°)"),
               ("recomputed", "Flexion − extension (°)")],
              "The prototype's rocker output over 18 crank turns (the paper's Table 2, goniometer "
              "± 0.05°), with the difference column recomputed from the two readings and the "
              f"mean and sample std recomputed (the paper: {paper_values.TABLE2_MEAN_DEG:.2f} ± "
              f"{paper_values.TABLE2_STD_DEG:.2f}°).",
              {k: ".2f" for k in ("flexion", "extension", "difference", "recomputed")})
    comparison_table(ctx, "prototype", reproduction.prototype_rows(mm),
                     f"The prototype against the model {_lengths_text(mm)} (section 6): Table 2's "
                     "statistics and the 5.41 % error.")
    ctx.summary.update({
        "measured_mean_deg": float(diff.mean()),
        "measured_std_deg": float(diff.std(ddof=1)),
        "model_range_deg": a.rocker_range_deg,
        "error_vs_model_pct": 100.0 * (diff.mean() - a.rocker_range_deg) / a.rocker_range_deg,
        "paper_error_pct": paper_values.PROTOTYPE_ERROR_PERCENT,
    })


#: The job, in report order. Add a line here (or call register_section) for a new section.
SECTIONS: list[Section] = [
    Section("kinematics", "Kinematics against the paper (section 5, Figure 10)", kinematics_section),
    Section("mechanism", "The mechanism over one cycle (Figure 9)", mechanism_section),
    Section("statics", "Input torque and singularity (Figures 6 and 7)", statics_section),
    Section("stress", "Link stresses (Table 1)", stress_section),
    Section("prototype", "The prototype (Table 2)", prototype_section),
    Section("section_sizing", "Section sizing, the second stage (eqs 32-33)", "studies.section_sizing:reproduce_section"),
    Section("nlp_vs_de", "The NLP against differential evolution", "studies.compare:reproduce_section"),
    Section("robustness", "Robustness: how reliably each solver reaches a verified optimum",
            "studies.robustness:reproduce_section"),
    Section("tolerance", "Tolerances: sensitivities, Monte Carlo and the prototype's 84 deg",
            "studies.tolerance:reproduce_section"),
    Section("patients", "Patients: who can use the device", "studies.patients:reproduce_section"),
]


#: Sections whose studies (on :mod:`studies.engine`) :func:`reproduce` starts ahead, all on
#: one pool of worker processes, their cases balanced together, while the other sections run
#: in this process: section name -> ``"module:function"`` giving ``(study module, config,
#: records directory)`` for a ReproduceConfig and an output directory (the section itself
#: then reads the outcome, :meth:`SectionContext.prefetched`). Only when every such study
#: runs on more than one process (not under --quick); the records are the same either way.
PREFETCH = {"nlp_vs_de": "studies.compare:reproduce_study",
            "robustness": "studies.robustness:reproduce_study"}


class _Prefetch:
    """The heavy sections' studies, submitted at once to one executor."""

    def __init__(self, batch, sections):
        self.batch = batch
        self.sections = list(sections)
        self.t0 = time.perf_counter()
        self.wall_time_s = None
        self._outcomes = None
        self._error = None

    def result(self) -> list:
        if self._outcomes is None and self._error is None:
            try:
                self._outcomes = self.batch.outcomes()
            except BaseException as exc:  # every section that waits for it fails with it
                self._error = exc
            self.wall_time_s = time.perf_counter() - self.t0
        if self._error is not None:
            raise self._error
        return self._outcomes


def start_prefetch(names: Sequence[str], config: ReproduceConfig, out_dir: Path, shared: dict) -> _Prefetch | None:
    """Submit the studies of the sections ``names`` that are in :data:`PREFETCH`, on one
    executor, and note them in ``shared`` for :meth:`SectionContext.prefetched`; None when
    there are none or any of them would run in one process."""
    from . import engine

    studies, sections = [], []
    for name in names:
        if name not in PREFETCH:
            continue
        module, _, attr = PREFETCH[name].partition(":")
        try:
            studies.append(getattr(importlib.import_module(module), attr)(config, out_dir))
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
    executor = next(iter(executors))
    prefetch = _Prefetch(engine.submit_many(studies, executor), sections)
    prefetch.executor = executor.describe()
    for index, (study, _, _) in enumerate(studies):
        shared[("prefetch", study)] = (prefetch, index)
    return prefetch


def register_section(name: str, title: str, fn: Callable | str, *, after: str | None = None,
                     replace: bool = False) -> Section:
    """Add a section to :data:`SECTIONS` (at the end, or after the named one).

    ``fn(ctx: SectionContext) -> None`` or ``"module:function"``. A name already registered
    is an error unless ``replace``.
    """
    section = Section(name, title, fn)
    names = [s.name for s in SECTIONS]
    if name in names:
        if not replace:
            raise ValueError(f"section {name!r} is already registered")
        SECTIONS[names.index(name)] = section
        return section
    if after is not None:
        if after not in names:
            raise ValueError(f"after = {after!r}: no such section; sections are {names}")
        SECTIONS.insert(names.index(after) + 1, section)
    else:
        SECTIONS.append(section)
    return section


# --- plan -> run -> records -> report ----------------------------------------------------------------

def plan(only: Sequence[str] | None = None) -> list[Section]:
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


#: Settings that change where the outputs go and whether the PDF is compiled, not what a
#: section writes: a change of these alone keeps the finished sections.
NOT_IN_CONFIG_KEY = ("out_dir", "compile_pdf")


def config_key(config: ReproduceConfig) -> str:
    """sha256 (16 hex digits) of the settings a section's outputs depend on."""
    return settings_digest({k: v for k, v in to_dict(config).items() if k not in NOT_IN_CONFIG_KEY})


def record_path(out_dir: Path, name: str) -> Path:
    return out_dir / RECORDS_DIR / f"{name}.json"


def output_paths(record: dict) -> list[str]:
    """Every file a section's record lists, relative to the output directory."""
    return [*(t["path"] for t in record["tables"]), *(p for f in record["figures"] for p in f["paths"]),
            *(f["path"] for f in record["files"])]


def reusable(record: dict | None, key: str, code: str, out_dir: Path) -> str | None:
    """Why ``record`` cannot be reused for a run with configuration key ``key`` and code
    version ``code``, or None when it can (see the module docstring)."""
    if record is None:
        return "no record"
    if record.get("status") != "ok":
        return f"status {record.get('status')!r}"
    resume = record.get("resume") or {}
    if resume.get("config_key") != key:
        return "other settings"
    if resume.get("code_version") != code:
        return "other code"
    digests = resume.get("outputs")
    try:
        listed = output_paths(record)
    except (KeyError, TypeError):
        return "record without its outputs"
    if not isinstance(digests, dict) or sorted(digests) != sorted(listed):
        return "outputs not recorded"
    for rel, digest in digests.items():
        path = out_dir / rel
        if not path.is_file() or file_digest(path) != digest:
            return f"{rel} missing or changed"
    return None


def run_section(section: Section, config: ReproduceConfig, out_dir: Path, shared: dict) -> dict:
    """Run one section; returns its record (also written to ``records/<name>.json``). An
    exception in the section is caught and recorded as ``status: failed``."""
    ctx = SectionContext(section.name, config, out_dir, shared)
    start = time.perf_counter()
    status, error, trace = "ok", None, None
    try:
        section.resolve()(ctx)
    except Exception as exc:  # a failed section is data for the report, not a crash
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        trace = traceback.format_exc()
    record = {
        "section": section.name, "title": section.title, "status": status, "error": error,
        "traceback": trace, "wall_time_s": time.perf_counter() - start,
        "summary": ctx.summary, "paper_vs_ours": ctx.comparisons, "text": ctx.text, "items": ctx.items,
        "tables": ctx.tables, "figures": ctx.figures, "files": ctx.files,
        "config": to_dict(config), "versions": shared.setdefault("versions", versions()),
    }
    # Written last, after every output is whole on disk: a record with these digests
    # proves its section finished (what a rerun needs to reuse it).
    record["resume"] = {"config_key": config_key(config), "code_version": code_version(),
                        "outputs": {rel: file_digest(out_dir / rel) for rel in output_paths(record)}}
    write_text(record_path(out_dir, section.name),
               json.dumps(jsonable(record), indent=2, allow_nan=False) + "\n")
    return record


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


def aggregate(records: Sequence[dict], config: ReproduceConfig, wall_time_s: float,
              pending: Sequence[str]) -> dict:
    """``summary.json``'s content from the records. Pure (no I/O)."""
    files = []
    for rec in records:
        files += [t["path"] for t in rec["tables"]]
        files += [p for f in rec["figures"] for p in f["paths"]]
        files += [f["path"] for f in rec["files"]]
    return {
        "tool": "ankle-design reproduce",
        "quick": config.quick,
        "wall_time_s": wall_time_s,
        "status": "ok" if all(r["status"] == "ok" for r in records) else "failed",
        "headline": {r["section"]: r["summary"] for r in records},
        "sections": {r["section"]: {"title": r["title"], "status": r["status"], "error": r["error"],
                                    "wall_time_s": r["wall_time_s"]} for r in records},
        "paper_vs_ours": [{"section": r["section"], **c} for r in records for c in r["paper_vs_ours"]],
        "scorecard": scorecard_rows(records),
        "pending_hooks": {name: HOOKS[name] for name in pending},
        "files": files,
        "config": to_dict(config),
        "versions": versions(),
    }


def _scorecard_record(records, out_dir: Path, pending) -> dict:
    """The report's opening section: the scorecard table and what is not yet in the job."""
    text = []
    if pending:
        text.append("Not yet in this job (hooks to be filled): " + "; ".join(
            f"{n}: {HOOKS[n]}" for n in pending) + ".")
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
    return {"title": "Scorecard", "status": "ok", "text": text, "tables": tables,
            "figures": [], "files": []}


def _claim_outputs(record: dict, shared: dict) -> None:
    """A reused section keeps its table and figure names, as if it had run."""
    for kind, key in (("table", "tables"), ("figure", "figures")):
        for item in record[key]:
            claim_name(shared, kind, item["name"])


def reproduce(config: ReproduceConfig, *, only: Sequence[str] | None = None,
              progress: bool = True, resume: bool = True) -> dict:
    """The whole job; returns the summary (also written to ``summary.json``). With
    ``resume``, finished sections of an earlier run into the same directory are reused
    (module docstring); ``summary["sections"][name]["reused"]`` says which."""
    out_dir = Path(config.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_partial_files(out_dir)
    sections = plan(only)
    registered = {s.name for s in SECTIONS}
    pending = [name for name in HOOKS if name not in registered]
    shared: dict = {}
    start = time.perf_counter()
    records, reused = [], set()
    key, code = config_key(config), code_version()
    done: dict[str, dict] = {}
    todo = []
    for section in sections:
        previous = load_record(record_path(out_dir, section.name)) if resume else None
        if resume and reusable(previous, key, code, out_dir) is None:
            _claim_outputs(previous, shared)
            done[section.name] = previous
            reused.add(section.name)
        else:
            todo.append(section)
    # the heavy sections' studies start now, on the worker processes, and those sections run
    # last, so this process makes the others' figures and tables meanwhile
    prefetch = start_prefetch([s.name for s in todo], config, out_dir, shared)
    if prefetch is not None:
        todo.sort(key=lambda s: s.name in PREFETCH)
    bar = tqdm(todo, desc="reproduce", unit="section", disable=not progress, file=sys.stderr)
    try:
        for section in bar:
            bar.set_postfix_str(section.name)
            done[section.name] = run_section(section, config, out_dir, shared)
    finally:
        bar.close()
        if prefetch is not None:
            prefetch.batch.cancel()  # nothing left to wait for, or an interruption
    records = [done[s.name] for s in sections]
    opening = _scorecard_record(records, out_dir, pending)
    design = config.design
    preface = [
        f"Design: {_lengths_text(design.lengths.as_mm())} (ground, crank, coupler, rocker); "
        f"{_load_text(design)}; {config.grid_points} crank angles for the figures"
        + (" (quick run)" if config.quick else "") + ".",
        "Generated by ankle-design reproduce; every number is recomputed from the model in "
        "formulation/ and compared with the paper's printed values (studies/paper_values.py).",
    ]
    tex = write_report(out_dir, [opening, *records], title=REPORT_TITLE, preface=preface)
    if config.compile_pdf:
        if progress:
            print("reproduce: compiling report.tex with pdflatex ...", file=sys.stderr)
        status = compile_report(tex)
    else:
        status = CompileStatus("skipped", "PDF not requested (compile_pdf = false or --no-pdf)")
    summary = aggregate(records, config, time.perf_counter() - start, pending)
    for name, sec in summary["sections"].items():
        sec["reused"] = name in reused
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


# --- command line ------------------------------------------------------------------------------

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
    parser.add_argument("--fresh", action="store_true",
                        help="run every section again (default: reuse the sections an earlier run "
                        "into the same --out finished with the same settings and code)")


def config_from_args(args) -> ReproduceConfig:
    if args.points is not None:
        check_count("--points", args.points, 4, MAX_POINTS, "also the NLP grid of nlp_vs_de")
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
    return dataclasses.replace(config, **changes) if changes else config


def prepare(args) -> ReproduceConfig:
    """Every check of the input, then the output directory: the configuration."""
    config = config_from_args(args)
    plan(args.only)  # unknown section names are errors before anything is written
    with naming("design.lengths"):
        require_crank_rocker(config.design.lengths)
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
    if summary["pending_hooks"]:
        print(f"  not yet in the job: {', '.join(summary['pending_hooks'])}")
    print(f"  summary: {out / 'summary.json'}")
    failed = [name for name, sec in summary["sections"].items() if sec["status"] != "ok"]
    if failed:
        print(f"ankle-design reproduce: error: section{'' if len(failed) == 1 else 's'} "
              f"{', '.join(failed)} failed; tracebacks in {out / RECORDS_DIR}/", file=sys.stderr)
    return 0 if summary["status"] == "ok" else 1


def main(argv=None) -> int:
    from .cli import main as cli_main

    return cli_main(["reproduce", *(argv or [])])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
