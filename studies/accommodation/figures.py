"""The accommodation study's pictures: the share fitted against the swing with its
uncertainty band, and who a device leaves out (and why) on the plane of the ankle limits,
for everyone and per sex and age band."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from formulation.population_data import AGE_BANDS

from ..reporting.figures import new_figure, save_figure
from .run import setting_swings_deg
from .study import LEFT_OUT_REASONS, verdicts_of

PLOT_MAX_PEOPLE = 20_000  # points per plane: the first people of the run (a larger cloud only blurs)
GROUPS = tuple((s, b) for s in ("female", "male") for b in AGE_BANDS)
GROUP_COLOURS = {("female", "20-44"): "tab:red", ("female", "45-69"): "tab:orange", ("male", "20-44"): "tab:blue",
                 ("male", "45-69"): "tab:purple"}
#: how each person is drawn on the ankle plane: fitted, or the reason they are left out
CLASS_STYLE = {"fitted": ("tab:green", "fitted"), "range": ("tab:red", "left out: range"),
               "use": ("tab:blue", "left out: use"), "between_settings": ("tab:orange", "left out: between settings"),
               "other": ("black", "left out: torque, stress or fit")}


def plot_share_vs_swing(curve: dict, devices, stem, dpi: int = 150) -> list[Path]:
    """Left: the share a one-setting device of each swing fits (nominal inputs, line) with the
    2.5-97.5 % band over the inputs' draws, each of ``devices`` ((label, swing, summary))
    marked with its sampled share, its sampling interval (thick) and its uncertainty interval
    (thin). Right: the same curve per sex and age band."""
    x = np.asarray(curve["swings_deg"])
    fig = new_figure(9.0, 3.6)
    ax_all, ax_groups = fig.subplots(1, 2, sharey=True)
    every = curve["everyone"]
    ax_all.fill_between(x, 100 * every["ci95"][0], 100 * every["ci95"][1], color="0.8", label="95 % over the inputs")
    ax_all.plot(x, 100 * every["nominal"], "k-", lw=1.2, label="closed form, nominal inputs")
    for (label, swing, s), marker in zip(devices, "osD^v"):
        share = 100 * s["share_fitted"]
        lo, hi = (100 * v for v in s["uncertainty"]["share_ci95"])
        slo, shi = (100 * v for v in s["share_ci95"])
        # the sampled share need not lie inside the inputs' interval (a small run's sampling noise)
        ax_all.vlines([swing], lo, hi, color="tab:red", lw=0.8)
        ax_all.plot([swing, swing], [lo, hi], "_", color="tab:red", ms=8)
        ax_all.vlines([swing], slo, shi, color="tab:red", lw=3)
        ax_all.plot([swing], [share], marker, color="tab:red", label=f"{label}: {share:.1f} % ({lo:.1f}-{hi:.1f} %)")
    for key in GROUPS:
        if key not in curve["groups"]:
            continue
        g = curve["groups"][key]
        colour = GROUP_COLOURS[key]
        ax_groups.fill_between(x, 100 * g["ci95"][0], 100 * g["ci95"][1], color=colour, alpha=0.2, lw=0)
        ax_groups.plot(x, 100 * g["nominal"], "-", color=colour, lw=1.2, label=f"{key[0]} {key[1]}")
    for ax in (ax_all, ax_groups):
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(0, 100)
        ax.set_xlabel("swing of a one-setting device (°)")
        ax.grid(alpha=0.3)
    ax_all.set_ylabel("people fitted (%)")
    ax_all.legend(loc="upper left", fontsize=7)
    ax_groups.legend(loc="upper left", fontsize=7)
    ax_all.set_title("everyone", fontsize=9)
    ax_groups.set_title("per sex and age band (bands: 95 % over the inputs)", fontsize=9)
    return save_figure(fig, stem, dpi=dpi)


def ankle_points(acc) -> dict:
    """The first :data:`PLOT_MAX_PEOPLE` people: sex, age band, dorsi- and plantarflexion, and
    their class (``fitted`` or a left-out reason, torque, stress and fit as ``other``)."""
    keys = ("sex", "age_band", "dorsiflexion_deg", "plantarflexion_deg")
    out = {k: [] for k in (*keys, "class")}
    n = 0
    for rec in acc.records():
        cols = rec["result"]["columns"]
        take = min(len(cols["sex"]), PLOT_MAX_PEOPLE - n)
        for k in keys:
            out[k] += cols[k][:take]
        reason = verdicts_of(cols, len(acc.config.settings_mm)).reason[:take]
        out["class"] += ["fitted" if r < 0 else LEFT_OUT_REASONS[r] if LEFT_OUT_REASONS[r] in CLASS_STYLE else "other"
                         for r in reason.tolist()]
        n += take
        if n >= PLOT_MAX_PEOPLE:
            break
    return {k: np.asarray(v) for k, v in out.items()}


def _use_boundary(p, swing: float, use_fraction: float, top_d: float) -> np.ndarray:
    """D on the use boundary P + D = swing / use_fraction (the top of the plot without one)."""
    return swing / use_fraction - p if use_fraction > 0 else np.full(len(p), top_d)


def _boundaries(ax, swings, mounting: str, use_fraction: float, end_margin_deg: float, p_range, top_d,
                label: bool = False) -> None:
    """Each setting's range boundary (solid) and use boundary (dashed) on the P x D plane, the
    band between them (where the setting fits) lightly shaded in the setting's colour; no band
    where the use boundary lies below the range boundary (no one fits there)."""
    p = np.linspace(0.0, p_range[1], 200)
    for k, s in enumerate(swings):
        colour = f"C{k % 10}" if len(swings) > 1 else "k"
        use = _use_boundary(p, s, use_fraction, top_d)
        if mounting == "window_centre":
            lower = s + 2 * end_margin_deg - p
            ax.plot(p, lower, "-", color=colour, lw=0.9, label=f"{s:.1f}°: range (solid), use (dashed)" if label
                    else None)
            ax.fill_between(p, lower, use, where=use >= lower, interpolate=True, color=colour, alpha=0.07, lw=0)
        else:
            edge = s / 2 + end_margin_deg
            ax.plot([edge, edge, p_range[1]], [top_d, edge, edge], "-", color=colour, lw=0.9,
                    label=f"{s:.1f}°: range (solid), use (dashed)" if label else None)
            q = np.linspace(edge, max(edge, p_range[1]), len(p))  # from the range boundary itself
            top = _use_boundary(q, s, use_fraction, top_d)
            ax.fill_between(q, edge, top, where=top >= edge, interpolate=True, color=colour, alpha=0.07, lw=0)
        if use_fraction > 0:
            ax.plot(p, use, ls=(0, (4, 2)), color=colour, lw=1.4)


def plot_ankle_planes(runs, stem, dpi: int = 150) -> list[Path]:
    """Per ``(title, run)`` of ``runs`` a row of the plantar x dorsiflexion plane: everyone, then
    each sex and age band; people coloured by fitted or why they are left out, each setting's
    range boundary solid and use boundary dashed (the fitted lie between them)."""
    fig = new_figure(13.0, 2.9 * len(runs))
    axes = np.atleast_2d(fig.subplots(len(runs), 1 + len(GROUPS), sharex=True, sharey=True))
    top_d, p_range = 0.0, [np.inf, 0.0]
    for (title, acc), row in zip(runs, axes):
        d = ankle_points(acc)
        cfg = acc.config
        swings = setting_swings_deg(cfg)
        top_d = max(top_d, float(d["dorsiflexion_deg"].max()) + 2)
        p_range = [min(p_range[0], max(1.0, float(d["plantarflexion_deg"].min()))),
                   max(p_range[1], float(d["plantarflexion_deg"].max()),
                       max(swings) / cfg.use_fraction + 2 * cfg.end_margin_deg if cfg.use_fraction > 0 else 0.0)]
        for j, ax in enumerate(row):
            keep = np.ones(len(d["sex"]), dtype=bool) if j == 0 else \
                (d["sex"] == GROUPS[j - 1][0]) & (d["age_band"] == GROUPS[j - 1][1])
            for cls, (colour, label) in CLASS_STYLE.items():
                m = keep & (d["class"] == cls)
                if m.any():  # one line of markers per class (rasterised: a PDF of 10^5 vector dots is slow)
                    ax.plot(d["plantarflexion_deg"][m], d["dorsiflexion_deg"][m], ".", ms=1.2, color=colour,
                            alpha=0.4, label=f"{label} ({int(m.sum())})" if j == 0 else None, rasterized=True)
            ax.set_ylim(0, top_d)
            _boundaries(ax, swings, cfg.mounting, cfg.use_fraction, cfg.end_margin_deg, p_range, top_d,
                        label=j == len(row) - 1)
            left = int((keep & (d["class"] != "fitted")).sum())
            name = "everyone" if j == 0 else f"{GROUPS[j - 1][0]} {GROUPS[j - 1][1]}"
            ax.set_title(f"{title}, {name}: {left} of {int(keep.sum())} left out" if j == 0 else
                         f"{name}: {left} of {int(keep.sum())} left out", fontsize=8)
            ax.set_xlabel("plantarflexion limit P (°)")
        row[0].legend(loc="upper right", markerscale=6, fontsize=6, handlelength=1)
        row[-1].legend(loc="upper right", fontsize=6, handlelength=1.5)
        row[0].set_ylabel("dorsiflexion limit D (°)")
    axes[0, 0].set_xlim(*p_range)
    return save_figure(fig, stem, dpi=dpi)
