"""The compare study's outputs: ``cases.csv``, the LaTeX tables (``nlp_vs_de.tex``, the
paper's DE in ``paper_de.tex``), the figures (the designs, objective against wall time) and
``summary.json``, for the command (:func:`write_outputs`) and for ``ankle-design
reproduce``'s section (:func:`write_section`)."""
from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from formulation.paper_values import PAPER_LENGTHS_MM

from solvers.atomic import write_text
from solvers.json_data import jsonable
from ..engine.provenance import versions
from ..reporting.csv_tables import csv_text as csv_text_of
from ..reporting import figures, latex
from . import PAPER_SOLVERS, SOLVER_BAND, SOLVER_DE, SOLVER_EXCHANGE, SOLVER_IPOPT, SOLVER_ORDER, UNITS, CompareConfig
from .summary import aggregate, distance_mm, scale_note


def paper_reading_rows(records: Sequence[dict], config: CompareConfig) -> list[dict]:
    """The paper's DE, per reading: each distinct design it found (lengths rounded to 0.1 mm)
    with its seeds, pseudo-objective and terms, and whether it meets our constraints; first
    the paper's own design under both readings. Deterministic (no I/O)."""
    from formulation.cycle import crank_grid
    from formulation.paper_model import PAPER_READINGS, paper_terms
    from solvers.verify import verify

    problem = config.problem("paper")
    theta2 = crank_grid(config.points)
    paper = np.array(PAPER_LENGTHS_MM)
    check = verify(paper, problem)
    rows = []
    for reading in PAPER_READINGS:
        t = {k: float(v[0]) for k, v in paper_terms(paper[:, None], reading, theta2, problem).items()}
        rows.append({"reading": reading, "design": "280/104/235/164 (paper)", "seeds": "",
                     "F": t["F"], "FO": t["FO"], "range": t["rocker_swing_deg"],
                     "gamma": f"{t['gamma_min_deg']:.1f}–{t['gamma_max_deg']:.1f}", "grashof": check.grashof,
                     "ours": "yes" if check.feasible else f"no: {check.worst_group}", "to_paper": 0.0})
    for solver in PAPER_SOLVERS:
        recs = [r for r in records if r["status"] == "ok" and r["case"]["objective"] == "paper"
                and r["case"]["solver"] == solver]
        groups: dict = {}
        for r in recs:
            key = tuple(round(v, 1) for v in r["result"]["lengths_mm"])
            groups.setdefault(key, []).append(r)
        for key, rs in sorted(groups.items(), key=lambda kv: kv[1][0]["result"]["extra"]["pseudo_objective"]):
            d = rs[0]["result"]
            t = d["extra"]["terms"]
            rows.append({"reading": solver.rsplit("-", 1)[1], "design": "/".join(f"{v:.1f}" for v in key),
                         "seeds": f"{len(rs)}/{len(recs)}", "F": d["extra"]["pseudo_objective"], "FO": t["FO"],
                         "range": t["rocker_swing_deg"],
                         "gamma": f"{t['gamma_min_deg']:.1f}–{t['gamma_max_deg']:.1f}",
                         "grashof": d["extra"]["grashof"],
                         "ours": "yes" if d["success"] else f"no: {d['extra']['worst_group']}",
                         "to_paper": distance_mm(d["lengths_mm"], PAPER_LENGTHS_MM)})
    return rows


PAPER_TABLE_COLUMNS = [("reading", "Reading"), ("design", "Design r1/r2/r3/r4 (mm)"), ("seeds", "Seeds"),
                       ("F", "Eq 31"), ("FO", "FO (°)"), ("range", "Swing (°)"), ("gamma", "γ (°)"),
                       ("grashof", "Linkage"), ("ours", "Meets ours"), ("to_paper", "To paper (mm)")]
PAPER_TABLE_FORMATS = {"F": ".5g", "FO": ".3f", "range": ".3f", "to_paper": ".1f"}


def paper_table_caption(config: CompareConfig) -> str:
    ground = (f"ground fixed at {config.ground_mm:g} mm" if config.ground_mm is not None else "ground free")
    return ("The paper's DE (population 50, 100–300 mm, " + ground + f", {config.points} crank angles) on its "
            "pseudo-objective eq 31 as printed and in the intended reading (formulation/paper_model.py): the distinct "
            "designs found over the seeds, the pseudo-objective and its FO = |min θ4| (interior angle), the "
            "rocker swing, the transmission-angle range, and whether the design meets our constraints "
            "(fine grid). First rows: the paper's own design under both readings.")


CSV_COLUMNS = ("objective", "solver", "seed", "status", "success", "converged", "fun", "max_violation",
               "wall_time_s", "nfev", "nit", "r1_mm", "r2_mm", "r3_mm", "r4_mm", "rocker_range_deg",
               "distance_to_ipopt_best_mm", "distance_to_paper_design_mm", "message")


def csv_text(records: Sequence[dict], summary: dict) -> str:
    """One row per case. Pure."""
    best = {r["objective"]: r["best_lengths_mm"] for r in summary["rows"] if r["solver"] == SOLVER_IPOPT}

    def row(rec: dict) -> dict:
        c, d = rec["case"], rec["result"] or {}
        x = d.get("lengths_mm") or [math.nan] * 4
        ref = best.get(c["objective"])
        return dict(zip(CSV_COLUMNS, [
            c["objective"], c["solver"], c["seed"], rec["status"], d.get("success"), d.get("converged"),
            d.get("fun"), d.get("max_violation"), d.get("wall_time_s"), d.get("nfev"), d.get("nit"),
            *x, d.get("rocker_range_deg"), distance_mm(x, ref) if ref else None,
            distance_mm(x, PAPER_LENGTHS_MM), d.get("message") or rec.get("error")]))

    return csv_text_of((row(rec) for rec in records), CSV_COLUMNS)


TABLE_COLUMNS = [("objective", "Objective"), ("solver", "Solver"), ("verified_text", "Verified"),
                 ("best", "Best"), ("median", "Median"), ("max_violation", "Max viol."),
                 ("median_wall_time_s", "Time (s)"), ("median_nfev", "f-evals"),
                 ("median_distance_mm", "Dist. (mm)"), ("best_to_paper_design_mm", "To paper (mm)")]

TABLE_FORMATS = {"best": ".6g", "median": ".6g", "max_violation": ".1e", "median_wall_time_s": ".3g",
                 "median_nfev": ".0f", "median_distance_mm": ".3g", "best_to_paper_design_mm": ".1f"}


def table_rows(summary: dict) -> list[dict]:
    return [{**r, "objective": f"{r['objective']} ({r['unit']})", "verified_text": f"{r['verified']}/{r['cases']}"}
            for r in summary["rows"]]


def table_caption(config: CompareConfig) -> str:
    de = ("" if config.de_seeds is None else
          f" (DE, ours, on the first {config.de_seeds} of them only, to keep the run short: its rows' Verified, "
          f"Best, Median and f-evals are over {config.de_seeds} runs)")
    return (f"IPOPT (best of {config.ipopt_starts} generated starts) against differential evolution over "
            f"{len(config.seeds)} seeds{de}, {config.points} crank angles; every design verified on the 0.01° grid. "
            f"Best/median over the verified designs; time and f-evals are medians per seed; Dist.: median "
            f"distance of the verified designs to IPOPT's best; To paper: best design to 280/104/235/164 mm. "
            f"Scale: {scale_note(config)}.")


TABLE_NOTES = (
    "ipopt-band: IPOPT allowed DE's rocker-range band (|range − target| ≤ 5e-5 · target), the reference "
    "for a DE gain that the band buys.",
    "f-evals: IPOPT's objective evaluations summed over its starts; DE's individuals evaluated "
    "(scipy's own nfev counts vectorised calls).",
    "de-paper-*: the paper's pseudo-objective (eqs 24–31) as printed / intended; verified against our "
    "constraints, so Verified counts designs that also meet them.",
)


#: The objective-against-time figure's marker per solver.
TIME_MARKERS = {SOLVER_IPOPT: "o", SOLVER_EXCHANGE: "D", SOLVER_BAND: "s", SOLVER_DE: "^", "de-paper-printed": "X",
                "de-paper-intended": "P"}


def objective_time_panels(records: Sequence[dict], config: CompareConfig) -> list[tuple[str, list[tuple]]]:
    """The objective-against-time figure's panels, one per objective: its title (with IPOPT's
    best verified objective, the reference) and per solver (label, marker, colour, wall times,
    objectives relative to the reference, verified). Pure."""
    panels = []
    for objective in config.objectives:
        mine = [r for r in records if r["status"] == "ok" and r["case"]["objective"] == objective
                and r["result"]["fun"] is not None]
        ref = [r["result"]["fun"] for r in mine if r["case"]["solver"] == SOLVER_IPOPT and r["result"]["success"]]
        f_ref = min(ref) if ref else 1.0
        series = []
        for k, solver in enumerate(SOLVER_ORDER):
            pts = [(r["result"]["wall_time_s"], r["result"]["fun"], r["result"]["success"])
                   for r in mine if r["case"]["solver"] == solver]
            if not pts:
                continue
            t, f, s = (np.array(v, dtype=float) for v in zip(*pts))
            series.append((solver, TIME_MARKERS[solver], f"C{k}", t, (f - f_ref) / abs(f_ref), s))
        panels.append((f"{objective} (IPOPT best {f_ref:.6g} {UNITS[objective]})", series))
    return panels


def objective_time_figure(records, config, stem, dpi=150):
    """Each solver's objective, relative to IPOPT's best, against its wall time per seed
    (:func:`studies.reporting.figures.plot_objective_vs_time`); ``<stem>.png/.pdf``."""
    return figures.plot_objective_vs_time(objective_time_panels(records, config), stem,
                                          ylabel="(objective − IPOPT best) / |IPOPT best|", dpi=dpi)


SAME_DESIGN_MM = 1.0  # DE's best within this of IPOPT's shares IPOPT's panel in the figure


def design_panels(summary: dict) -> dict:
    """Label -> lengths for the designs figure: the paper's design, then for each objective
    IPOPT's best verified design, titled with DE's distance from it, and DE's own panel only
    when DE's best is more than :data:`SAME_DESIGN_MM` away (or IPOPT has none)."""
    out = {"paper's design": list(PAPER_LENGTHS_MM)}
    rows = {(r["objective"], r["solver"]): r for r in summary["rows"]}
    for objective in dict.fromkeys(r["objective"] for r in summary["rows"]):
        ip, dr = rows.get((objective, SOLVER_IPOPT)), rows.get((objective, SOLVER_DE))
        ip_x = ip["best_lengths_mm"] if ip else None
        de_x = dr["best_lengths_mm"] if dr else None
        if ip_x and de_x and distance_mm(ip_x, de_x) <= SAME_DESIGN_MM:
            out[f"{objective}: IPOPT (DE within {distance_mm(ip_x, de_x):.2g} mm)"] = ip_x
            continue
        if ip_x:
            out[f"{objective}: IPOPT"] = ip_x
        if de_x:
            out[f"{objective}: DE"] = de_x
    return out


def tables(records: Sequence[dict], summary: dict, config: CompareConfig) -> list[tuple]:
    """The study's LaTeX tables as (name, rows, columns, caption, formats, notes):
    ``nlp_vs_de`` and, with the paper's readings and objective, ``paper_de``; the command and
    the reproduce section write these same tables."""
    specs = [("nlp_vs_de", table_rows(summary), TABLE_COLUMNS, table_caption(config), TABLE_FORMATS, TABLE_NOTES)]
    if config.paper_readings and "paper" in config.objectives:
        specs.append(("paper_de", paper_reading_rows(records, config), PAPER_TABLE_COLUMNS,
                      paper_table_caption(config), PAPER_TABLE_FORMATS, ()))
    return specs


def write_outputs(summary: dict, config: CompareConfig, out_dir, *, records: Sequence[dict], dpi: int = 150) -> dict:
    """CSV, summary.json, the LaTeX tables and the figures of ``summary`` (:func:`aggregate`
    of ``records``, whose cases the CSV, the paper's table and the time figure show one by
    one); returns the document written to summary.json."""
    out_dir = Path(out_dir)
    write_text(out_dir / "cases.csv", csv_text(records, summary))
    specs = tables(records, summary, config)
    for name, rows, columns, caption, formats, notes in specs:
        latex.write_table(rows, columns, out_dir / f"{name}.tex", caption, f"tab:{name}", formats, notes=notes)
    files = ["cases.csv", *(f"{spec[0]}.tex" for spec in specs)]
    figures.plot_designs(design_panels(summary), out_dir / "designs", dpi=dpi)
    objective_time_figure(records, config, out_dir / "objective_vs_time", dpi)
    doc = {"tool": "ankle-design compare", **summary, "config": dataclasses.asdict(config), "versions": versions(),
           "files": [*files, "designs.png", "designs.pdf", "objective_vs_time.png", "objective_vs_time.pdf",
                     "summary.json"]}
    write_text(out_dir / "summary.json", json.dumps(jsonable(doc), indent=2, allow_nan=False) + "\n")
    return doc


def write_section(ctx, outcome, config: CompareConfig, data_dir: Path) -> None:
    """``ankle-design reproduce``'s "nlp_vs_de" from the study's ``outcome``: the findings,
    tables/nlp_vs_de.tex (and paper_de.tex), figures/designs and nlp_vs_de_time, the CSV
    under ``data_dir`` and the section's headline numbers."""
    records = outcome.records
    summary = aggregate(records, config)
    ctx.paragraph(f"{scale_note(config).capitalize()}. Findings:")
    ctx.bullets(f + "." for f in summary["findings"])
    for name, rows, columns, caption, formats, notes in tables(records, summary, config):
        ctx.table(name, rows, columns, caption, formats, notes=notes)
    panels = design_panels(summary)
    ctx.figure("designs", "The paper's design and, for each objective, the best verified design of IPOPT "
               f"(and of DE, drawn apart only when it is more than {SAME_DESIGN_MM:g} mm away), each at its two "
               f"dead centres ({scale_note(config)}).",
               lambda stem: figures.plot_designs(panels, stem, dpi=ctx.dpi), width=1.0)
    ctx.figure("nlp_vs_de_time", "Objective against wall time per seed, each solver and objective "
               "(hollow: not verified feasible).",
               lambda stem: objective_time_figure(records, config, stem, ctx.dpi), width=1.0)
    csv_path = data_dir / "cases.csv"
    write_text(csv_path, csv_text(records, summary))
    ctx.file(csv_path, "one row per (objective, solver, seed) case of the NLP-versus-DE study (CSV)")
    ctx.summary.update({"headline": summary["headline"], "findings": summary["findings"],
                        "scale": summary["scale"], "errors": summary["errors"],
                        "seeds": list(config.seeds), "points": config.points,
                        "cases_run": outcome.ran, "cases_reused": outcome.reused})
