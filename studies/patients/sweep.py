"""The population sweep, `ankle-design patients --sweep`: a device checked over heights x
masses per sex (and with ``--redesign`` each patient's own device), as heat maps of the
hand-torque margin, the smallest factor of safety and the verdict. The grid's patients run as
a cohort on the study engine (:mod:`studies.patients.cohort`), one block per grid row."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from formulation.design import Design
from formulation.patient import SEXES, LoadModel, Patient, percentile_table

from .cohort import CohortStudyConfig
from .cohort import run as cohort_run
from .rows import CHECK_POINTS, REDESIGN_BOUNDS_MM, device_text, write_rows_csv

DEFAULT_HEIGHTS_M = (1.45, 2.00)
DEFAULT_MASSES_KG = (40.0, 150.0)


def grid_patients(heights_m, masses_kg, base: dict) -> tuple:
    """The sweep's patients, ``(id, Patient)``, per sex, mass and height in that order (a grid
    row, one mass at every height, is consecutive)."""
    return tuple((f"{sex}-m{i:03d}-h{j:03d}", Patient(height_m=float(h), mass_kg=float(m), sex=sex, **base))
                 for sex in SEXES for i, m in enumerate(masses_kg) for j, h in enumerate(heights_m))


def sweep(design: Design, model: LoadModel, heights_m, masses_kg, base: dict, mounting: str, out_dir,
          points: int = CHECK_POINTS, redesign: bool = False, solver: str = "sqp", nlp_points: int = 360,
          bounds_mm=REDESIGN_BOUNDS_MM, safety_fraction: float = 0.9, design_mm=None, jobs: int | None = 1,
          scheduler: str | None = None, progress: bool = False, time_ratio_bounds=None) -> dict:
    """{sex: {"torque_margin", "min_factor_of_safety", "verdict" (codes): 2-D arrays [mass, height]}},
    the grid's patients run as a cohort on the engine (records under ``out_dir/records``, one
    block per grid row: a rerun resumes). With ``redesign`` also the device designed for each
    patient (:func:`studies.patients.rows.redesign`, started from its nearest neighbour of the
    row): its peak hand torque ("redesign_hand_torque_nm") and rocker length
    ("redesign_rocker_mm"), NaN where no verified design was found."""
    config = CohortStudyConfig(patients=grid_patients(heights_m, masses_kg, base),
                               design_mm=tuple(design.lengths.as_mm()) if design_mm is None else tuple(design_mm),
                               model=model, mounting=mounting, redesign=redesign, safety_fraction=safety_fraction,
                               points=nlp_points, bounds_mm=tuple(bounds_mm), solver=solver,
                               time_ratio_bounds=time_ratio_bounds and tuple(time_ratio_bounds),
                               block_size=len(heights_m), check_points=points, jobs=jobs, scheduler=scheduler)
    run = cohort_run(config, out_dir, progress=progress)
    if run.errors:
        raise RuntimeError(f"sweep blocks raised: {', '.join(run.errors)} (tracebacks in {Path(out_dir) / 'records'})")
    shape = (len(masses_kg), len(heights_m))
    out = {sex: {"torque_margin": np.empty(shape), "min_factor_of_safety": np.empty(shape),
                 "verdict": np.empty(shape, dtype=int)} | ({"redesign_hand_torque_nm": np.full(shape, np.nan),
                                                            "redesign_rocker_mm": np.full(shape, np.nan)}
                                                           if redesign else {}) for sex in SEXES}
    for row in run.rows():
        sex, mi, hj = row["id"].split("-")
        g, ij = out[sex], (int(mi[1:]), int(hj[1:]))
        g["torque_margin"][ij], g["min_factor_of_safety"][ij] = row["torque_margin"], row["min_factor_of_safety"]
        g["verdict"][ij] = verdict_code(row["verdict"])
        rd = row.get("redesign")
        if rd and rd["success"] and rd["hand_torque_nm"] is not None:
            g["redesign_hand_torque_nm"][ij], g["redesign_rocker_mm"][ij] = rd["hand_torque_nm"], rd["lengths_mm"][3]
    return out


CRITERIA = ("range", "torque", "stress", "fit")
VERDICT_LABELS = ("pass", *(f"fail: {c}" for c in CRITERIA), "fail: several")


def verdict_code(v: dict) -> int:
    failed = [k for k in CRITERIA if v[k] == "fail"]
    if not failed:
        return 0
    return len(CRITERIA) + 1 if len(failed) > 1 else 1 + CRITERIA.index(failed[0])


def plot_heat_maps(heights_m, masses_kg, grids: dict, quantity: str, stem, *, title: str, dpi: int = 150,
                   nhanes: bool = True) -> list[Path]:
    """One panel per sex of ``grids[sex][quantity]`` over height x mass; png + pdf."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from ..reporting.figures import new_figure, save_figure

    fig = new_figure(9.0, 3.8)
    axes = fig.subplots(1, len(grids), sharey=True)
    dh, dm = (heights_m[-1] - heights_m[0]) / (len(heights_m) - 1), (masses_kg[-1] - masses_kg[0]) / (len(masses_kg) - 1)
    ext = [heights_m[0] - dh / 2, heights_m[-1] + dh / 2, masses_kg[0] - dm / 2, masses_kg[-1] + dm / 2]
    if quantity == "verdict":
        cmap = ListedColormap(["tab:green", "tab:orange", "tab:red", "tab:purple", "tab:brown", "0.3"])
        norm = BoundaryNorm(np.arange(-0.5, len(VERDICT_LABELS)), cmap.N)
    else:
        cmap, norm = "viridis", None
    t = percentile_table() if nhanes else {}
    for ax, (sex, g) in zip(np.atleast_1d(axes), grids.items()):
        im = ax.imshow(g[quantity], origin="lower", aspect="auto", extent=ext, cmap=cmap, norm=norm,
                       interpolation="nearest")
        if t:
            for pct in (5, 50, 95):
                ax.plot(t[("height_m", sex, pct)].value, t[("mass_kg", sex, pct)].value, "w^", ms=6, mec="k",
                        label="NHANES 5th/50th/95th" if pct == 5 else None)
        ax.set_title(sex)
        if t:
            ax.legend(loc="upper left", fontsize="small")
        ax.set_xlabel("height (m)")
        if quantity != "verdict":
            fig.colorbar(im, ax=ax)
    np.atleast_1d(axes)[0].set_ylabel("body mass (kg)")
    if quantity == "verdict":
        cb = fig.colorbar(im, ax=list(np.atleast_1d(axes)), ticks=range(len(VERDICT_LABELS)))
        cb.ax.set_yticklabels(VERDICT_LABELS)
    fig.suptitle(title)
    return save_figure(fig, stem, dpi=dpi)


SWEEP_TITLES = {"torque_margin": "hand-torque margin (available / needed)",
                "min_factor_of_safety": "smallest factor of safety of the links",
                "verdict": "verdict"}
REDESIGN_TITLES = {"redesign_hand_torque_nm": "each patient's own device: peak hand torque (N m)",
                   "redesign_rocker_mm": "each patient's own device: rocker r4 (mm)"}


def write_sweep(out: Path, request, progress: bool = False, dpi: int = 150) -> dict:
    """The sweep of a :class:`studies.patients.request.PatientsRequest` (its heights x masses
    on its ``grid``, its device, load and redesign) run and written into ``out``."""
    design = request.device
    heights = np.linspace(*request.heights_m, request.grid)
    masses = np.linspace(*request.masses_kg, request.grid)
    grids = sweep(design, request.model, heights, masses, request.base, request.mounting, out,
                  redesign=request.redesign, solver=request.solver, nlp_points=request.points,
                  bounds_mm=request.bounds_mm, safety_fraction=request.safety_fraction, design_mm=request.design,
                  jobs=request.jobs, scheduler=request.scheduler, progress=progress,
                  time_ratio_bounds=request.time_ratio_bounds)
    rows = []
    for sex, g in grids.items():
        for i, m in enumerate(masses):
            for j, h in enumerate(heights):
                row = {"sex": sex, "height_m": h, "mass_kg": m, "torque_margin": g["torque_margin"][i, j],
                       "min_factor_of_safety": g["min_factor_of_safety"][i, j],
                       "verdict": VERDICT_LABELS[g["verdict"][i, j]]}
                for q in REDESIGN_TITLES:
                    if q in g:  # an empty cell (no verified design) stays empty in the CSV
                        row[q] = None if np.isnan(g[q][i, j]) else float(g[q][i, j])
                rows.append(row)
    paths = [write_rows_csv(out / "sweep.csv", rows, rows[0].keys())]
    titles = {**SWEEP_TITLES, **(REDESIGN_TITLES if request.redesign else {})}
    for q, title in titles.items():
        prefix = "" if q in REDESIGN_TITLES else f"{device_text(design)}: "
        paths += plot_heat_maps(heights, masses, grids, q, out / f"sweep_{q}", title=prefix + title, dpi=dpi)
    return {"paths": paths, "grids": grids, "heights_m": heights, "masses_kg": masses}
