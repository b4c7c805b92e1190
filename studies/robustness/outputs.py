"""What the robustness study writes: the cases CSV, the success and optima LaTeX tables, the
figures (basins, success against the target, wall times), `summary.json`, and the reproduce
section."""
from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from solvers.registry import NLP_SOLVERS  # ipopt, sqp, ipopt-exchange, sqp-exchange (lazy imports)

from solvers.atomic import write_text
from ..reporting.csv_tables import csv_text as csv_text_of
from solvers.json_data import jsonable
from . import DE_GENERATOR, SHAPE_GROUND_MM, RobustnessConfig, Variant, plan, run_study
from .summary import aggregate, percent_text, row_key


STUDY = "studies.robustness"  # the study module the engine runs (plan, solve_case)

CSV_COLUMNS = ("name", "objective", "solver", "variant", "generator", "index", "seed", "status", "success",
               "converged", "fun", "max_violation", "nit", "nfev", "wall_time_s", "x0_r1_mm", "x0_r2_mm",
               "x0_r3_mm", "x0_r4_mm", "r1_mm", "r2_mm", "r3_mm", "r4_mm", "rocker_range_deg", "message")


def csv_text(records: Sequence[dict]) -> str:
    """One row per case. Pure."""
    return csv_text_of((_csv_row(r) for r in records), CSV_COLUMNS)


def _csv_row(r: dict) -> dict:
    d = r["result"] or {}
    x0 = r["case"]["x0_mm"] or [None] * 4
    x = d.get("x") or [None] * 4
    return {"name": r["name"], **{k: r["case"][k] for k in ("objective", "solver", "variant", "generator", "index",
                                                             "seed")},
            "status": d.get("status", r["status"]), "success": d.get("success", False),
            "converged": d.get("converged"), "fun": d.get("fun"), "max_violation": d.get("max_violation"),
            "nit": d.get("nit"), "nfev": d.get("nfev"), "wall_time_s": d.get("wall_time_s"),
            **{f"x0_r{i + 1}_mm": x0[i] for i in range(4)}, **{f"r{i + 1}_mm": x[i] for i in range(4)},
            "rocker_range_deg": d.get("rocker_range_deg"), "message": d.get("message", r.get("error"))}


SUCCESS_COLUMNS = [("objective", "Objective"), ("solver", "Solver"), ("variant", "Variant"),
                   ("generator", "Starts"), ("verified_text", "Verified"), ("rate_text", "Rate (95 % CI)"),
                   ("best_fun", "Best"), ("distinct_optima", "Optima"), ("median_nit", "Iter."),
                   ("median_wall_time_s", "Time (s)"), ("p90_wall_time_s", "p90 (s)")]


SUCCESS_FORMATS = {"best_fun": ".6g", "median_nit": ".0f", "median_wall_time_s": ".3g", "p90_wall_time_s": ".3g",
                   "distinct_optima": ".0f"}


OPTIMA_COLUMNS = [("objective", "Objective"), ("solver", "Solver"), ("variant", "Variant"), ("rank", "#"),
                  ("design", "r1/r2/r3/r4 (mm)"), ("fun", "Objective value"), ("count", "Reached")]


def success_table_rows(summary: dict) -> list[dict]:
    out = []
    for r in summary["rows"]:
        ci = r["success_ci95"]
        rate = f"{percent_text(r['success_rate'])} ({percent_text(ci[0])}–{percent_text(ci[1])})" if ci else "–"
        out.append({**r, "objective": f"{r['objective']} ({r['unit']})", "rate_text": rate,
                    "verified_text": f"{r['verified']}/{r['starts']}",
                    "best_fun": r["best_fun"] if r["best_fun"] is not None else "none verified"})
    return out


def optima_table_rows(summary: dict, top: int = 5) -> list[dict]:
    out = []
    for r in summary["rows"]:
        for k, o in enumerate(r["optima"][:top], start=1):
            out.append({"objective": r["objective"], "solver": r["solver"], "variant": r["variant"],
                        "rank": k, "design": "/".join(f"{v:.1f}" for v in o["lengths_mm"]),
                        "fun": f"{o['fun']:.6g} {r['unit']}", "count": f"{o['count']}/{r['verified']}"})
    return out


def _variants_text(config: RobustnessConfig) -> str:
    parts = []
    for v in config.variants:
        ground = f"ground {v.ground_mm:g} mm" if v.ground_mm is not None else "ground free"
        parts.append(f"{v.name}: {v.target_range_deg:g}° swing, γ in {v.transmission_min_deg:g}–"
                     f"{v.transmission_max_deg:g}°, {v.lower_mm:g}–{v.upper_mm:g} mm, {ground}, N = {v.points}")
    return "; ".join(parts)


def success_caption(config: RobustnessConfig) -> str:
    return (f"Robustness: verified designs out of K starts (NLP: generated starts; DE: seeds), the success rate "
            f"with its 95 % Wilson interval, the best objective, the distinct verified optima (within "
            f"{config.cluster_tol_mm:g} mm), median iterations and wall time per start. Variants: "
            f"{_variants_text(config)}.")


def optima_caption(config: RobustnessConfig) -> str:
    return (f"The distinct verified optima each solver reached (at most five per row, best first; designs within "
            f"{config.cluster_tol_mm:g} mm of a better one count as the same optimum), and how many of the "
            "verified starts reached each.")


def _figure(ncols: int, width: float = 3.2, height: float = 3.0):
    from ..reporting.figures import new_figure

    fig = new_figure(width * ncols, height)
    return fig, np.atleast_1d(fig.subplots(1, ncols, squeeze=False)).ravel()


def plot_basins(records, summary, config, stem, dpi=150):
    """The starts of the first NLP solver, variant and generator on the (crank, coupler)
    slice of the length box, coloured by the optimum they reached (x: not verified)."""
    from ..reporting.figures import save_figure

    solver = next((s for s in config.solvers if s in NLP_SOLVERS), None)
    variant, generator = config.variants[0].name, config.generators[0]
    fig, axes = _figure(len(config.objectives))
    rows = {row_key(r): r for r in summary["rows"]}
    for ax, objective in zip(axes, config.objectives):
        row = rows.get((objective, solver, variant, generator))
        mine = [r for r in records if r["status"] == "ok" and row_key(r["case"]) == (objective, solver, variant, generator)]
        if row is None or not mine:
            ax.set_axis_off()
            continue
        shape = row["shape_clustered"]
        for r in mine:
            x0, d = r["case"]["x0_mm"], r["result"]
            if not d["success"]:
                ax.plot(x0[1], x0[2], "x", color="0.5", ms=4)
                continue
            target = np.asarray(d["x"], float) * ((SHAPE_GROUND_MM / d["x"][0]) if shape else 1.0)
            dist = [np.linalg.norm(target - np.asarray(o["lengths_mm"], float) * (
                (SHAPE_GROUND_MM / o["lengths_mm"][0]) if shape else 1.0)) for o in row["optima"]]
            k = int(np.argmin(dist))
            ax.plot(x0[1], x0[2], "o", color=f"C{k % 10}", ms=4, label=f"optimum {k + 1}")
        handles, labels = ax.get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        ax.legend(unique.values(), unique.keys(), fontsize=6, loc="best")
        ax.set_xlabel("start crank r2 (mm)")
        ax.set_ylabel("start coupler r3 (mm)")
        ax.set_title(f"{objective}: {row['verified']}/{row['starts']} verified ({solver})", fontsize=8)
        ax.grid(True, lw=0.4, alpha=0.5)
    return save_figure(fig, stem, dpi)


def plot_success_vs_target(summary, config, stem, dpi=150):
    """Success rate (with its interval) against the variants' target swing, per solver."""
    from ..reporting.figures import save_figure

    fig, axes = _figure(len(config.objectives))
    targets = {v.name: v.target_range_deg for v in config.variants}
    for ax, objective in zip(axes, config.objectives):
        for k, solver in enumerate(config.solvers):
            pts = sorted((targets[r["variant"]], r["success_rate"], r["success_ci95"]) for r in summary["rows"]
                         if r["objective"] == objective and r["solver"] == solver
                         and r["generator"] in (config.generators[0], DE_GENERATOR))
            if not pts:
                continue
            t = np.array([p[0] for p in pts])
            rate = np.array([p[1] for p in pts])
            lo = np.array([p[2][0] for p in pts])
            hi = np.array([p[2][1] for p in pts])
            # the interval's ends carry rounding (1 - 1e-16 at n/n): never a negative bar
            yerr = np.clip([100 * (rate - lo), 100 * (hi - rate)], 0.0, None)
            ax.errorbar(t + 0.4 * (k - 2), 100 * rate, yerr=yerr, marker="o",
                        ms=3, capsize=2, lw=0.8, color=f"C{k}", label=solver)
        ax.set_ylim(-5, 105)
        ax.set_xlabel("target swing (deg)")
        ax.set_ylabel("verified (%)")
        ax.set_title(objective, fontsize=8)
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=6)
    return save_figure(fig, stem, dpi)


def plot_wall_times(records, config, stem, dpi=150):
    """The distribution of wall time per case, per solver (log scale), all objectives."""
    from ..reporting.figures import save_figure

    fig, (ax,) = _figure(1, width=5.0, height=3.0)
    data, labels = [], []
    for solver in config.solvers:
        t = [r["result"]["wall_time_s"] for r in records if r["status"] == "ok" and r["case"]["solver"] == solver]
        if t:
            data.append(t)
            labels.append(solver)
    if data:
        ax.boxplot(data, tick_labels=labels, showfliers=True)
        ax.set_yscale("log")
        ax.tick_params(axis="x", labelrotation=20, labelsize=7)
    ax.set_ylabel("wall time per start or seed (s)")
    ax.grid(True, axis="y", lw=0.4, alpha=0.5)
    return save_figure(fig, stem, dpi)


FIGURES = ("basins", "success_vs_target", "wall_times")


def write_outputs(summary: dict, config: RobustnessConfig, out_dir, *, records: Sequence[dict], dpi: int = 150,
                  wall_time_s: float | None = None) -> dict:
    """cases.csv, the two LaTeX tables, the three figures and summary.json of ``summary``
    (:func:`aggregate` of ``records``, whose starts the CSV and the basins and wall-time
    figures show one by one); returns the document written to summary.json."""
    from ..reporting import latex

    out_dir = Path(out_dir)
    write_text(out_dir / "cases.csv", csv_text(records))
    latex.write_table(success_table_rows(summary), SUCCESS_COLUMNS, out_dir / "robustness.tex",
                      success_caption(config), "tab:robustness", SUCCESS_FORMATS)
    latex.write_table(optima_table_rows(summary), OPTIMA_COLUMNS, out_dir / "robustness_optima.tex",
                      optima_caption(config), "tab:robustness_optima")
    plot_basins(records, summary, config, out_dir / "basins", dpi)
    plot_success_vs_target(summary, config, out_dir / "success_vs_target", dpi)
    plot_wall_times(records, config, out_dir / "wall_times", dpi)
    from ..engine.provenance import code_version, versions

    doc = {"tool": "ankle-design robustness", **summary, "wall_time_s": wall_time_s,
           "config": dataclasses.asdict(config), "versions": versions(), "code_version": code_version(STUDY),
           "files": ["cases.csv", "robustness.tex", "robustness_optima.tex",
                     *(f"{f}.{ext}" for f in FIGURES for ext in ("png", "pdf")), "summary.json"]}
    write_text(out_dir / "summary.json", json.dumps(jsonable(doc), indent=2, allow_nan=False) + "\n")
    return doc


def reproduce_config(rconfig, de_maxiter: int, de_tol: float, de_popsize: int) -> RobustnessConfig:
    """The robustness study of ``ankle-design reproduce``: every objective, the four NLP
    solvers from K Sobol starts and DE from a few seeds at the reproduce grid (fewer starts and
    seeds with --quick), DE with the given settings (the job's nlp_vs_de section's, whose runs
    its DE rows are: studies.paper.shared_runs)."""
    quick = rconfig.quick
    return RobustnessConfig(starts=4 if quick else 20, de_starts=1 if quick else 3, solvers=(*NLP_SOLVERS, "de"),
                            variants=(Variant(points=rconfig.grid_points),), de_maxiter=de_maxiter, de_tol=de_tol,
                            de_popsize=de_popsize, design=rconfig.design, jobs=rconfig.study_jobs,
                            scheduler=rconfig.scheduler)


def reproduce_study(rconfig, out_dir, **de_settings) -> tuple[str, RobustnessConfig, Path]:
    """What ``ankle-design reproduce`` runs of the robustness study on the engine: (module, its
    config, its directory), the NLP solvers of :func:`reproduce_config` (its DE rows are read
    from the DE runs the job makes anyway)."""
    config = reproduce_config(rconfig, **de_settings)
    return STUDY, dataclasses.replace(config, solvers=NLP_SOLVERS), Path(out_dir) / "data" / "robustness"


def reproduce_section(ctx, config: RobustnessConfig, de_records: Sequence[dict]) -> None:
    """``ankle-design reproduce``'s "robustness" for ``config`` (:func:`reproduce_config`): the
    NLP solvers' cases on the engine (records under data/robustness/) and the DE rows from
    ``de_records``, records of this study's DE cases made elsewhere with the same settings."""
    study, nlp_config, data_dir = STUDY, dataclasses.replace(config, solvers=NLP_SOLVERS), \
        Path(ctx.out_dir) / "data" / "robustness"
    data_dir.mkdir(parents=True, exist_ok=True)
    outcome = ctx.prefetched(study) or run_study(nlp_config, data_dir)
    order = {c.name: i for i, c in enumerate(plan(config))}
    records = sorted([*outcome.records, *de_records], key=lambda r: order[r["name"]])
    summary = aggregate(records, config)
    ctx.bullets(summary["findings"])
    ctx.table("robustness", success_table_rows(summary), SUCCESS_COLUMNS, success_caption(config), SUCCESS_FORMATS)
    ctx.table("robustness_optima", optima_table_rows(summary), OPTIMA_COLUMNS, optima_caption(config))
    ctx.figure("robustness_basins", "Starts of IPOPT on the (crank, coupler) slice of the length box, coloured by "
               "the verified optimum they reached (x: not verified).",
               lambda stem: plot_basins(records, summary, config, stem, ctx.dpi), width=1.0)
    ctx.figure("robustness_wall_times", "Wall time per start (NLP) or per seed (DE).",
               lambda stem: plot_wall_times(records, config, stem, ctx.dpi), width=0.6)
    csv_path = data_dir / "cases.csv"
    write_text(csv_path, csv_text(records))
    ctx.file(csv_path, "one row per start or seed of the robustness study (CSV)")
    ctx.summary.update({"rows": [{k: r[k] for k in ("objective", "solver", "starts", "verified", "success_rate",
                                                    "success_ci95", "best_fun", "distinct_optima")}
                                 for r in summary["rows"]],
                        "errors": summary["errors"], "cases_run": outcome.ran, "cases_reused": outcome.reused})
