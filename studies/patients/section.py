"""The patients section of `ankle-design reproduce`: the paper's subject and the NHANES
percentile patients checked on the configured design, the hand-torque heat map, and one
cohort device for the percentile patients."""
from __future__ import annotations

import dataclasses

import numpy as np

from formulation.design import Design
from formulation.patient import (LoadModel, Patient, check_device)

from .cohort_file import percentile_cohort
from .device import TABLE_COLUMNS as COHORT_TABLE_COLUMNS
from .device import TABLE_FORMATS as COHORT_TABLE_FORMATS
from .device import design_cohort_device, device_config, setting_rows
from .rows import CHECK_POINTS, COHORT_CAPTION, REDESIGN_BOUNDS_MM, TEX_COLUMNS, TEX_FORMATS, public_json, check_summary, device_text, flat_row
from .sweep import DEFAULT_HEIGHTS_M, DEFAULT_MASSES_KG, plot_heat_maps, sweep

# progressive therapy for the percentile patients' 80 deg window, the last kept at 0.9 of it
REPRODUCE_SETTINGS_DEG = (40.0, 55.0, 72.0)


def reproduce_section(ctx) -> None:
    """The paper's subject, the NHANES percentile patients and one heat map, for the
    configured design (a coarser sweep under ``--quick``)."""
    design = dataclasses.replace(Design(), lengths=ctx.config.design.lengths)
    model = LoadModel()
    subject = check_summary(check_device(Patient.paper_subject(), design, model))
    rows = [{"id": "paper subject", **subject}]
    rows += [{"id": pid, **check_summary(check_device(p, design, model))} for pid, p in percentile_cohort()]
    flat = [flat_row(r) for r in rows]
    ctx.table("patients_percentiles", flat, TEX_COLUMNS,
              COHORT_CAPTION.format(device=device_text(design), fos=design.safety_factor)
              + " Rows: the paper's 1.80 m, 150 kg subject (a man), then NHANES 2021-2023 adults with the "
                "same percentile of height and mass (a convention, not a joint percentile); ankle window "
                "50/30 deg, full strength, Winter's foot + shank weight at the foot's centre of mass with "
                "the heel at O4.",
              {k: v for k, v in TEX_FORMATS.items() if k in dict(TEX_COLUMNS)})
    grid = 5 if ctx.config.quick else 12
    heights, masses = np.linspace(*DEFAULT_HEIGHTS_M, grid), np.linspace(*DEFAULT_MASSES_KG, grid)
    grids = sweep(design, model, heights, masses, {}, "window_centre", ctx.data_path("patients_sweep"),
                  points=720 if ctx.config.quick else CHECK_POINTS, design_mm=ctx.config.design.lengths.as_mm())
    ctx.figure("patients_torque_margin",
               f"Hand-torque margin (available arm torque / peak hand torque through the 11:33 chain) of the "
               f"device {device_text(design)} over heights {DEFAULT_HEIGHTS_M[0]:g}-{DEFAULT_HEIGHTS_M[1]:g} m "
               f"and masses {DEFAULT_MASSES_KG[0]:g}-{DEFAULT_MASSES_KG[1]:g} kg ({grid} x {grid} per sex; "
               "71 / 33 N m for men / women at full strength). Triangles: NHANES 5th/50th/95th percentile.",
               lambda stem: plot_heat_maps(heights, masses, grids, "torque_margin", stem,
                                           title="hand-torque margin", dpi=ctx.dpi))
    device = design_cohort_device(*_device_inputs(ctx.config))
    c, wc = device["common_mm"], device["worst_case"]
    ctx.table("patients_cohort_device", setting_rows(device), COHORT_TABLE_COLUMNS,
              f"One device for the NHANES percentile patients: ground {c['ground']:.2f}, coupler "
              f"{c['coupler']:.2f}, rocker {c['rocker']:.2f} mm and a crank hole per swing setting, least peak "
              f"hand torque of the worst setting at the load of {wc['load_patient']} against the "
              f"{wc['hand_capacity_nm']:g} N m of {wc['capacity_patient']}; every setting "
              f"{'verified' if device['success'] else 'NOT verified'} on the 0.01° grid "
              f"({'120' if ctx.config.quick else '360'}-angle NLP grid).",
              {k: v for k, v in COHORT_TABLE_FORMATS.items()})
    worst = {sex: float(np.min(g["torque_margin"])) for sex, g in grids.items()}
    ctx.bullets([
        f"The paper's subject: F_E = {subject['load_n']:.2f} N at r_E = {subject['load_arm_mm']:.1f} mm (heel at "
        f"O4, load at the foot's centre of mass) gives {subject['max_input_torque_nm']:.2f} N m on the crank, "
        f"not the paper's 3.82 N m (which any F_E r_E = 7.532 N m gives, docs/MODEL.md); "
        f"{subject['hand_torque_nm']:.2f} N m at the hand against 71 N m available.",
        f"Smallest hand-torque margin over the sweep: {worst['female']:.1f} (women), {worst['male']:.1f} (men): "
        "at full strength torque never limits who can use the paper's device; neither does stress "
        f"(smallest factor of safety {min(float(np.min(g['min_factor_of_safety'])) for g in grids.values()):.1f}). "
        "The range of motion does: the swing of "
        f"{subject['device_swing_deg']:.2f} deg is unsafe for any patient whose ankle window is smaller.",
    ])
    ctx.summary.update({"cohort_device": {k: public_json(device[k]) for k in ("success", "common_mm", "cranks_mm",
                                                                             "max_hand_torque_nm", "max_violation")},
                        "paper_subject": public_json(subject), "min_torque_margin": worst,
                        "sweep_grid": grid, "percentile_rows": len(rows) - 1})


def _device_inputs(rconfig) -> tuple:
    """(patients, settings, load model, base design, crank points, length bounds) of the
    section's one device for the percentile patients: what it designs, and what
    :func:`compiled_structures` compiles ahead for."""
    design = dataclasses.replace(Design(), lengths=rconfig.design.lengths)
    return (percentile_cohort(), REPRODUCE_SETTINGS_DEG, LoadModel(), design, 120 if rconfig.quick else 360,
            REDESIGN_BOUNDS_MM)


def compiled_structures(rconfig) -> list:
    """The NLP structures this section solves, (problem, multi-setting): the cohort device's,
    whose pieces ``ankle-design reproduce`` starts compiling at its start."""
    return [(device_config(*_device_inputs(rconfig)).problem(), True)]
