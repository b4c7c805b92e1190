"""The classical study's outputs: the grid of least worst deviations (:func:`aggregate`, pure
over the records), ``classical.tex`` (swing by family in rows, Q in columns), ``cases.csv``,
the design chart ``classical_chart.{png,pdf}`` (:mod:`studies.classical.chart`),
``summary.json``, and the published example beside ours; for the command
(:func:`write_outputs`) and for ``ankle-design reproduce``'s section (:func:`write_section`)."""
from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from solvers.atomic import write_text
from solvers.json_data import jsonable
from ..engine.provenance import versions
from ..reporting import csv_tables, latex
from .. import engine
from . import FAMILIES, UNIT, Case, ClassicalConfig

#: The worked example of the classical transmission-angle problem as quoted in the
#: literature: ground, swing, time ratio, and the optimum's lengths and least transmission
#: angle, to the digits quoted.
PUBLISHED_EXAMPLE = {"ground_mm": 120.0, "swing_deg": 80.0, "time_ratio": 10 / 9,
                     "crank_mm": 46.7, "coupler_mm": 116.0, "rocker_mm": 73.9, "least_transmission_deg": 37.7}


def aggregate(records: Sequence[dict], config: ClassicalConfig) -> dict:
    """{"cells": [{swing_deg, time_ratio, stroke, deviation_deg (None: no verified design),
    attained, lengths_mm, on_box, status, kind}], "errors", "unverified" (the cells whose NLP ended
    without a verified design, by case name), "range_deg", "findings"}, in plan order. Pure."""
    cells, errors = [], []
    for rec in records:
        case = rec["case"]
        if rec["status"] != "ok":
            errors.append(Case(**case).name)
            continue
        res = rec["result"]
        cells.append({"swing_deg": case["swing_deg"], "time_ratio": case["time_ratio"], "stroke": case["stroke"],
                      "deviation_deg": res["deviation_deg"], "attained": res["attained"],
                      "lengths_mm": res["lengths_mm"] if res["attained"] else None,
                      "on_box": res.get("on_box", []), "status": res.get("status", "limit"), "kind": res["kind"],
                      "time_ratio_found": res.get("time_ratio"), "slow_stroke_found": res.get("slow_stroke")})
    found = [c["deviation_deg"] for c in cells if c["attained"]]
    findings = []
    if found:
        findings.append(f"least worst deviation over the verified designs from {min(found):.2f} to "
                        f"{max(found):.2f} deg (best least transmission angle {90 - max(found):.2f} to "
                        f"{90 - min(found):.2f} deg)")
    pairs = {}
    for c in cells:
        if c["stroke"] in FAMILIES and c["attained"]:
            pairs.setdefault((c["swing_deg"], c["time_ratio"]), {})[c["stroke"]] = c["deviation_deg"]
    both = [p for p in pairs.values() if len(p) == 2]
    if both:
        better = sum(p["with-crank"] < p["against-crank"] for p in both)
        findings.append(f"the family whose slow stroke has the rocker turning with the crank is the better one in "
                        f"{better} of the {len(both)} cells where both exist")
    missing = [c for c in cells if c["stroke"] in FAMILIES and not c["attained"]]
    if missing:
        findings.append(f"{len(missing)} cells without a verified crank-rocker: " + ", ".join(
            f"{c['swing_deg']:g} deg / Q {c['time_ratio']:g} / {c['stroke']}" for c in missing))
    if any(c["on_box"] for c in cells):
        findings.append("cells with a length on the box (the box's value, not the classical optimum): " + ", ".join(
            f"{c['swing_deg']:g} deg / Q {c['time_ratio']:g} / {c['stroke']}" for c in cells if c["on_box"]))
    unverified = [Case(c["swing_deg"], c["time_ratio"], c["stroke"]).name for c in cells
                  if c["kind"] == "nlp" and not c["attained"]]
    return {"cells": cells, "errors": errors, "unverified": unverified, "findings": findings,
            "range_deg": [min(found), max(found)] if found else None}


def table_rows(summary: dict, config: ClassicalConfig) -> tuple[list[dict], list[tuple]]:
    """(rows, columns) of ``classical.tex``: one row per swing and family, one column per Q
    (Q = 1, where the families are one, the closed-form limit in both rows)."""
    by = {(c["swing_deg"], c["time_ratio"], c["stroke"]): c for c in summary["cells"]}
    columns = [("swing", "ψ (°)"), ("family", "Slow stroke: rocker turning")] + [(f"q{i}", f"Q = {q:g}")
                                                                 for i, q in enumerate(config.time_ratios)]
    rows = []
    for swing in config.swings_deg:
        for family in FAMILIES:
            row = {"swing": float(swing), "family": family.replace("-", " the ")}
            for i, q in enumerate(config.time_ratios):
                cell = by.get((float(swing), float(q), UNIT if q == 1.0 else family))
                if cell is None or cell["deviation_deg"] is None:
                    row[f"q{i}"] = None
                else:
                    mark = "*" if not cell["attained"] else (" (box)" if cell["on_box"] else "")
                    row[f"q{i}"] = f"{cell['deviation_deg']:.2f}{mark}"
            rows.append(row)
    return rows, columns


def table_caption(config: ClassicalConfig) -> str:
    return ("The classical crank–rocker problem: the least worst transmission-angle deviation "
            "max|γ − 90°| (degrees; 90° minus it is the best least transmission angle) over the "
            "crank–rockers of swing ψ and time ratio Q, for each family of slow stroke apart, by the NLP "
            f"({config.solver}, {config.points} crank angles, {config.starts} starts on the family itself, "
            f"ground {config.ground_mm:g} mm, box {config.lower_mm:g}–{config.upper_mm:g} mm); every design "
            "verified on the 0.01° grid. A dash: no crank–rocker of that ψ, Q and family. *: Q = 1, no "
            "optimum: ψ/2 is approached only as the coupler grows without bound.")


TABLE_NOTES = ("(box): a length lies on the box, so the value is the box's, not the classical optimum.",)


CSV_COLUMNS = ("swing_deg", "time_ratio", "slow_stroke", "deviation_deg", "least_transmission_deg", "attained",
               "ground_mm", "crank_mm", "coupler_mm", "rocker_mm", "on_box", "status")


def csv_text(summary: dict) -> str:
    """One row per cell; empty cells where the cell has no verified design."""
    rows = []
    for c in summary["cells"]:
        dev = c["deviation_deg"]
        rows.append({"swing_deg": c["swing_deg"], "time_ratio": c["time_ratio"], "slow_stroke": c["stroke"],
                     "deviation_deg": dev, "least_transmission_deg": None if dev is None else 90.0 - dev,
                     "attained": c["attained"], **dict(zip(CSV_COLUMNS[6:10], c["lengths_mm"] or [None] * 4)),
                     "on_box": " ".join(c["on_box"]), "status": c["status"]})
    return csv_tables.csv_text(rows, CSV_COLUMNS)


def published_example(config: ClassicalConfig) -> dict:
    """The published example solved as a case of this study (its settings, its ground):
    both families, the better one kept; {"quoted", "ours", "family", "rows"}."""
    import dataclasses

    ex = PUBLISHED_EXAMPLE
    econfig = dataclasses.replace(config, ground_mm=ex["ground_mm"], swings_deg=(ex["swing_deg"],),
                                  time_ratios=(ex["time_ratio"],))  # its plan: the example, both families
    results = {c.stroke: r for c, r in engine.solve_here("studies.classical", econfig)}
    ok = {f: r for f, r in results.items() if r["attained"]}
    family = min(ok, key=lambda f: ok[f]["deviation_deg"])
    r = ok[family]
    ours = {"crank_mm": r["lengths_mm"][1], "coupler_mm": r["lengths_mm"][2], "rocker_mm": r["lengths_mm"][3],
            "least_transmission_deg": 90.0 - r["deviation_deg"]}
    names = {"crank_mm": ("crank", "mm"), "coupler_mm": ("coupler", "mm"), "rocker_mm": ("rocker", "mm"),
             "least_transmission_deg": ("least transmission angle", "°")}
    rows = [{"quantity": names[k][0], "quoted": ex[k], "ours": ours[k], "difference": ours[k] - ex[k],
             "unit": names[k][1]} for k in names]
    return {"quoted": ex, "ours": ours, "family": family, "rows": rows,
            "other_family_deviation_deg": {f: results[f]["deviation_deg"] for f in FAMILIES}}


EXAMPLE_COLUMNS = [("quantity", "Quantity"), ("quoted", "Quoted"), ("ours", "Ours"),
                   ("difference", "Ours − quoted"), ("unit", "Unit")]
EXAMPLE_FORMATS = {"quoted": "g", "ours": ".3f", "difference": "+.3f"}


def example_caption(example: dict) -> str:
    q = example["quoted"]
    return (f"A published example of the classical problem: ground {q['ground_mm']:g} mm, swing "
            f"{q['swing_deg']:g}°, Q = 10/9. Quoted (to the digits quoted) beside this study's optimum, "
            f"whose slow stroke has the rocker turning {example['family'].split('-')[0]} the crank.")


def write_chart(summary: dict, config: ClassicalConfig, stem, dpi: int = 150) -> list:
    from .chart import plot_design_chart

    return plot_design_chart(summary["cells"], config.time_ratios, stem, dpi=dpi)


def write_outputs(summary: dict, config: ClassicalConfig, out_dir) -> dict:
    """``classical.tex``, ``cases.csv``, ``classical_chart.{png,pdf}`` and ``summary.json``
    of ``summary`` (:func:`aggregate`) under ``out_dir``; returns the summary."""
    out_dir = Path(out_dir)
    rows, columns = table_rows(summary, config)
    latex.write_table(rows, columns, out_dir / "classical.tex", table_caption(config), "tab:classical",
                      {"swing": "g"}, notes=TABLE_NOTES)
    write_text(out_dir / "cases.csv", csv_text(summary))
    write_chart(summary, config, out_dir / "classical_chart")
    write_text(out_dir / "summary.json", json.dumps(jsonable({**summary, "versions": versions()}), indent=1) + "\n")
    return summary


def write_section(ctx, outcome, config: ClassicalConfig, data_dir: Path) -> None:
    """``ankle-design reproduce``'s "classical" from the study's ``outcome``: the findings,
    tables/classical.tex, tables/classical_example.tex, figures/classical_chart, the CSV
    under ``data_dir`` and the section's headline numbers."""
    summary = aggregate(outcome.records, config)
    example = published_example(config)
    ctx.paragraph("The classical crank–rocker synthesis, stated with the two numbers of every textbook: the "
                  "rocker's swing and the time ratio Q (slow stroke over fast stroke at a constant crank "
                  "speed). The paper's design has Q = 1.095 without having chosen it. Findings:")
    ctx.bullets(f + "." for f in summary["findings"])
    rows, columns = table_rows(summary, config)
    ctx.table("classical", rows, columns, table_caption(config), {"swing": "g"}, notes=TABLE_NOTES)
    ctx.table("classical_example", example["rows"], EXAMPLE_COLUMNS, example_caption(example), EXAMPLE_FORMATS)
    ctx.figure("classical_chart", "Design chart of the classical problem: the best least transmission angle "
               "(left axis; the least worst deviation max|γ − 90°| on the right) against the swing, one curve "
               "per time ratio, the two families of slow stroke apart (solid: rocker turning with the crank, "
               "dashed: against it); dotted: Q = 1, the limit ψ/2 that no crank–rocker reaches.",
               lambda stem: write_chart(summary, config, stem, ctx.dpi), width=1.0)
    csv_path = data_dir / "cases.csv"
    write_text(csv_path, csv_text(summary))
    ctx.file(csv_path, "one row per (swing, time ratio, family) cell of the classical study (CSV)")
    ctx.summary.update({"range_deg": summary["range_deg"], "findings": summary["findings"],
                        "errors": summary["errors"], "published_example": example["ours"],
                        "published_example_family": example["family"],
                        "swings_deg": list(config.swings_deg), "time_ratios": list(config.time_ratios),
                        "cases_run": outcome.ran, "cases_reused": outcome.reused})
