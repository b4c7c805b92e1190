"""The trade-off study's outputs: ``tradeoff.json`` (every front point's objectives, lengths,
active constraints and ``verified``; the anchors, the dominated and failed points, the knee,
the reference design against the front, the findings), ``front.csv`` (the project's one
CSV writer), ``tradeoff.tex`` and ``front.{png,pdf}`` (the front, the knee and the reference
design marked)."""
from __future__ import annotations

import json
import math
from pathlib import Path

from solvers.atomic import write_text
from solvers.json_data import jsonable
from ..engine.provenance import code_version, versions
from ..reporting import latex
from ..reporting.csv_tables import write_csv
from ..reporting.figures import new_figure, save_figure
from . import TradeoffConfig, fine_objectives
from .front import collect

CSV_COLUMNS = ("index", "source", "epsilon", "limit_used", "objective_a", "objective_b", "ground_mm", "crank_mm",
               "coupler_mm", "rocker_mm", "active_groups", "verified", "start", "nit", "max_violation")


def reference_objectives(config: TradeoffConfig) -> dict | None:
    """The reference design's objectives on the fine grid, and whether it meets the design
    constraints (its worst violation, :func:`solvers.verify.verify`)."""
    if config.reference_mm is None:
        return None
    from solvers.verify import verify

    check = verify(config.reference_mm, config.problem(config.objectives[0]), config.design)
    return {"lengths_mm": list(config.reference_mm), "objectives": fine_objectives(config.reference_mm, config),
            "feasible": check.feasible, "worst_group": check.worst_group, "max_violation": check.max_violation}


def summarise(outcome: dict, config: TradeoffConfig) -> dict:
    """:func:`studies.tradeoff.front.collect` over a run's records (``run_study``'s dict)."""
    chains = outcome["chains"]
    return collect(outcome["anchors"].records, chains.records if chains is not None else None, config,
                   reference_objectives(config))


def active_groups(names) -> str:
    """Active rows by group, each with its count (``transmission_max, epigraph_pos x2``)."""
    counts: dict[str, int] = {}
    for n in names:
        g = n.split("[", 1)[0]
        counts[g] = counts.get(g, 0) + 1
    return ", ".join(g if c == 1 else f"{g} x{c}" for g, c in counts.items())


def front_rows(summary: dict) -> list[dict]:
    """One row per front point, in the CSV's columns."""
    a, b = summary["objectives"]
    rows = []
    for p in summary["front"]:
        rows.append({"index": p["index"], "source": p["source"], "epsilon": p["epsilon"],
                     "limit_used": p["limit_used"], "objective_a": p["objectives"][a],
                     "objective_b": p["objectives"][b],
                     **dict(zip(("ground_mm", "crank_mm", "coupler_mm", "rocker_mm"), p["lengths_mm"])),
                     "active_groups": active_groups(p["active"]), "verified": p["verified"], "start": p["start"],
                     "nit": p["nit"], "max_violation": p["max_violation"],
                     "knee": p["index"] == summary["knee"]})
    return rows


def table_columns(summary: dict) -> list[tuple[str, str]]:
    a, b = summary["objectives"]
    ua, ub = (summary["units"][n] for n in (a, b))
    return [("index", "Point"), ("objective_b", f"{b} ({ub})"), ("objective_a", f"{a} ({ua})"),
            ("ground_mm", "r1 (mm)"), ("crank_mm", "r2 (mm)"), ("coupler_mm", "r3 (mm)"), ("rocker_mm", "r4 (mm)"),
            ("active_groups", "Active constraints"), ("mark", "")]


def table_rows(summary: dict) -> list[dict]:
    rows = front_rows(summary)
    for r in rows:
        r["mark"] = "knee" if r["knee"] else ""
    return rows


TABLE_FORMATS = {"objective_a": ".5g", "objective_b": ".5g", "ground_mm": ".2f", "crank_mm": ".2f",
                 "coupler_mm": ".2f", "rocker_mm": ".2f"}


def table_caption(summary: dict, config: TradeoffConfig) -> str:
    a, b = summary["objectives"]
    return (f"Pareto front of {a} against {b} by the epsilon-constraint method: {a} minimised with {b} held "
            f"to each limit, every point verified on the 0.01 deg grid (both objectives from that grid), "
            f"dominated points removed; {config.target_range_deg:g} deg swing, ground "
            f"{'free' if config.ground_mm is None else f'{config.ground_mm:g} mm'}, "
            f"{config.grid_points}-angle NLP grid.")


def plot_front(summary: dict, stem, dpi: int = 150, reference_label: str = "the paper's device") -> list[Path]:
    """B (x) against A (y): the front's points joined in order, the dominated and failed points,
    the knee, and the reference design with its gaps to the front (dotted)."""

    a, b = summary["objectives"]
    fig = new_figure(6.0, 4.2, layout=None)
    ax = fig.add_subplot(1, 1, 1)
    xy = lambda pts: ([p["objectives"][b] for p in pts], [p["objectives"][a] for p in pts])  # noqa: E731
    front = summary["front"]
    if front:
        ax.plot(*xy(front), "-o", color="tab:blue", ms=4, lw=1.2, label="verified front")
    dominated = [p for p in summary["dominated"] if p["objectives"]]
    if dominated:
        ax.plot(*xy(dominated), "x", color="0.5", ms=6, label="dominated (removed)")
    knee = next((p for p in front if p["index"] == summary["knee"]), None)
    if knee is not None:
        ax.plot(*xy([knee]), "*", color="tab:orange", ms=14, zorder=5, label="knee")
    ref = summary.get("reference")
    if ref is not None:
        rx, ry = ref["objectives"][b], ref["objectives"][a]
        ax.plot([rx], [ry], "D", color="tab:red", ms=7, zorder=6,
                label=reference_label + ("" if ref["feasible"] else " (off the constraints)"))
        if ref["front_a_at_its_b"] is not None:
            ax.plot([rx, rx], [ry, ref["front_a_at_its_b"]], ":", color="tab:red", lw=1.2)
        if ref["front_b_at_its_a"] is not None:
            ax.plot([rx, ref["front_b_at_its_a"]], [ry, ry], ":", color="tab:red", lw=1.2)
    ua, ub = (summary["units"][n] for n in (a, b))
    ax.set_xlabel(f"{b} ({ub})")
    ax.set_ylabel(f"{a} ({ua})")
    ax.grid(True, lw=0.4, alpha=0.5)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return save_figure(fig, stem, dpi)


def document(summary: dict, config: TradeoffConfig, wall_time_s: float | None, run: dict | None = None) -> dict:
    """``tradeoff.json``'s content."""
    import dataclasses

    extra = {} if run is None else {"cases_run": run["ran"], "cases_reused": run["reused"]}
    return {"tool": "ankle-design tradeoff", **summary, "wall_time_s": wall_time_s, **extra,
            "config": dataclasses.asdict(config), "versions": versions(), "code_version": code_version("studies.tradeoff.chains"),
            "files": ["tradeoff.json", "front.csv", "tradeoff.tex", "front.png", "front.pdf"]}


def write_outputs(summary: dict, config: TradeoffConfig, out_dir, wall_time_s: float | None = None,
                  run: dict | None = None, dpi: int = 150) -> dict:
    """Every output file under ``out_dir``; returns the JSON document written."""
    out_dir = Path(out_dir)
    doc = document(summary, config, wall_time_s, run)
    write_csv(out_dir / "front.csv", front_rows(summary), CSV_COLUMNS)
    latex.write_table(table_rows(summary), table_columns(summary), out_dir / "tradeoff.tex",
                      table_caption(summary, config), "tab:tradeoff", TABLE_FORMATS)
    plot_front(summary, out_dir / "front", dpi)
    write_text(out_dir / "tradeoff.json", json.dumps(jsonable(doc), indent=1, allow_nan=False) + "\n")
    return doc


def has_front(summary: dict) -> bool:
    """Whether the run made a front (both anchors verified, at least one point on it)."""
    return bool(summary["front"]) and all(math.isfinite(v) for p in summary["front"]
                                          for v in p["objectives"].values())
