"""``ankle-design accommodation``: who in a population a device fits, and the K crank settings
that fit the most people.

The people are drawn from the published population model (:mod:`formulation.population_data`,
:mod:`studies.accommodation.population`); each is checked as
:func:`formulation.patient.check_device` checks a patient (:mod:`studies.accommodation.check`)
on the study engine (:mod:`studies.accommodation.study`: records, resume, ``--jobs``,
``--scheduler``). Outputs under ``--out``: ``people.csv`` (every person's inputs and
verdicts), ``accommodation.json`` (the share fitted with its 95 % Wilson interval and its
interval from the model's uncertain inputs with their tornado, the share no setting passes
per verdict, the people left out by reason, per sex and age band), and with
``--optimize-settings K`` ``settings.csv``, ``settings.tex`` and ``settings_share.{png,pdf}``
(the best share for k = 1..K settings with its upper bound), plus ``share_vs_swing.{png,pdf}``
(the share a one-setting device fits against its swing, with the uncertainty band, the
device marked) and ``left_out.{png,pdf}`` (who is fitted and why the others are left out, on
the plane of the ankle limits with each setting's range and use boundaries, everyone and per
sex and age band).
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from formulation.design import MIN_CRANK_HOLE_SPACING_MM, LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.patient import FOOT_LENGTHS
from formulation.population_data import AGE_BANDS, PARETIC_STAGES, ROM_SD_SOURCES

from .. import engine
from ..validate import UsageError, check_count, check_range, finite_float, naming, prepare_out_dir
from . import population, settings
from .study import (BLOCK_SIZE, MAX_END_MARGIN_DEG, MAX_PD_CORRELATION, MAX_PEOPLE, MAX_SETTINGS, MOUNTINGS,
                    AccommodationConfig)
from .uncertainty import MAX_DRAWS, UncertaintyConfig

MAX_OPTIMIZED_SETTINGS = 5
SHARE_CURVE_DEG = tuple(float(v) for v in range(0, 101, 2))  # share_vs_swing: one-setting devices of 0..100 deg


def add_arguments(parser: argparse.ArgumentParser) -> None:
    arg = parser.add_argument
    arg("--people", type=int, default=10_000, help=f"people drawn, 1..{MAX_PEOPLE} (default: %(default)s)")
    arg("--seed", type=int, default=0, help="seed of the population, 0..2**32-1 (default: %(default)s)")
    arg("--sex", choices=population.SEX_CHOICES, default="both",
        help="draw women, men or both (half each) (default: %(default)s)")
    arg("--age-band", choices=("both", *AGE_BANDS), default="both",
        help="age band of the ankle norms and of the height-mass correlation (both: half each) (default: %(default)s)")
    arg("--rom-sd", choices=ROM_SD_SOURCES, default="boone_azen",
        help="the ankle limits' SD assumed (Soucie 2011 gives none): Boone & Azen 4.1 / 5.9 deg, Roaas & "
        "Andersson 5.8 / 7.5 deg (default: %(default)s)")
    strength = parser.add_mutually_exclusive_group()
    strength.add_argument("--strength-fraction", type=finite_float, default=1.0,
                          help="every arm's torque as this fraction of the paper's 71 / 33 N m, in (0, 1] "
                          "(default: %(default)s)")
    strength.add_argument("--paretic", choices=PARETIC_STAGES, default=None,
                          help="a paretic arm: the fraction uniform on Stock 2019's 0.37-0.43 (early) or "
                          "0.74-0.80 (late) (default: healthy)")
    arg("--foot-length", choices=FOOT_LENGTHS, default="ansur",
        help="foot length on stature for the load arm: measured ANSUR II lines or de Leva's ratios "
        "(default: %(default)s)")
    arg("--pd-correlation", type=finite_float, default=0.0,
        help=f"correlation of a person's plantar- and dorsiflexion limits, in [-{MAX_PD_CORRELATION:g}, "
        f"{MAX_PD_CORRELATION:g}] (none published) (default: %(default)s)")
    arg("--mounting", choices=MOUNTINGS, default="window_centre",
        help="how the foot plate sits in the ankle's window (default: %(default)s)")
    arg("--use-fraction", type=finite_float, default=0.8,
        help="a setting fits only if its swing is at least this fraction of the person's P + D, in [0, 1] "
        "(default: %(default)s)")
    arg("--end-margin-deg", type=finite_float, default=0.0,
        help=f"the swing must stop this far short of each passive end-range, deg, in [0, {MAX_END_MARGIN_DEG:g}] "
        "(default: %(default)s: driven to both ends)")
    device = parser.add_mutually_exclusive_group()
    device.add_argument("--settings-deg", type=finite_float, nargs="+", default=None, metavar="DEG",
                        help=f"crank settings of one common linkage (the --design's ground, coupler and rocker), "
                        f"1..{MAX_SETTINGS} swings in deg, each verified on the 0.01 deg grid (default: the "
                        "--design as it is)")
    device.add_argument("--optimize-settings", type=int, default=None, metavar="K",
                        help=f"find the 1..K settings (K in 1..{MAX_OPTIMIZED_SETTINGS}) of the --design's common "
                        "linkage that fit the most people")
    arg("--design", type=finite_float, nargs=4, default=list(PAPER_LENGTHS_MM), metavar=("R1", "R2", "R3", "R4"),
        help="the device's ground, crank, coupler and rocker, mm (default: the paper's %(default)s)")
    arg("--candidate-step-deg", type=finite_float, default=settings.CANDIDATE_STEP_DEG,
        help="spacing of the optimiser's candidate swings, deg, in [0.01, 5] (default: %(default)s)")
    arg("--min-hole-spacing-mm", type=finite_float, default=MIN_CRANK_HOLE_SPACING_MM,
        help="the optimiser keeps its crank holes at least this far apart, mm, in [0, 100] (default: "
        "%(default)s, the build pack's minimum)")
    arg("--uncertainty-draws", type=int, default=UncertaintyConfig.draws,
        help=f"draws of the model's uncertain inputs for the share's interval, 10..{MAX_DRAWS} (default: %(default)s)")
    arg("--uncertainty-seed", type=int, default=UncertaintyConfig.seed,
        help="seed of those draws, 0..2**32-1 (default: %(default)s)")
    arg("--block-size", type=int, default=BLOCK_SIZE, help="people per record, 1..1000000 (default: %(default)s)")
    arg("--out", metavar="DIR", required=True, help="output directory; records in DIR/records/")
    arg("--json", action="store_true", help="print the summary as one JSON object")
    arg("--no-figures", action="store_true", help="write no figures, only the tables, people.csv and "
        "accommodation.json (faster for batches of runs)")
    engine.add_executor_arguments(parser)
    arg("--no-progress", action="store_true", help="no progress bar on stderr")


def prepare(args):
    """Every check of the input, then the output directory: (config, K or None, out)."""
    check_count("--people", args.people, 1, MAX_PEOPLE, "people")
    check_count("--seed", args.seed, 0, 2**32 - 1)
    check_count("--block-size", args.block_size, 1, 1_000_000, "people per record")
    if args.jobs is not None:
        check_count("--jobs", args.jobs, 1, 256, "local processes")
    check_range("--strength-fraction", args.strength_fraction, 0.0, 1.0, "", lo_open=True)
    check_range("--use-fraction", args.use_fraction, 0.0, 1.0, "")
    check_range("--candidate-step-deg", args.candidate_step_deg, 0.01, 5.0, "deg")
    check_range("--min-hole-spacing-mm", args.min_hole_spacing_mm, 0.0, 100.0, "mm")
    check_range("--pd-correlation", args.pd_correlation, -MAX_PD_CORRELATION, MAX_PD_CORRELATION, "")
    check_range("--end-margin-deg", args.end_margin_deg, 0.0, MAX_END_MARGIN_DEG, "deg")
    check_count("--uncertainty-draws", args.uncertainty_draws, 10, MAX_DRAWS)
    check_count("--uncertainty-seed", args.uncertainty_seed, 0, 2**32 - 1)
    with naming("--design"):
        require_crank_rocker(LinkLengths.from_mm(*args.design))
    common = (args.design[0], args.design[2], args.design[3])
    settings_mm = (tuple(float(v) for v in args.design),)
    k = None
    if args.settings_deg is not None:
        if not 1 <= len(args.settings_deg) <= MAX_SETTINGS:
            raise UsageError(f"--settings-deg: {len(args.settings_deg)} values; expected 1..{MAX_SETTINGS} swings, deg")
        if len(set(args.settings_deg)) != len(args.settings_deg):
            raise UsageError(f"--settings-deg = {' '.join(f'{v:g}' for v in args.settings_deg)}: a setting repeats")
        with naming("--settings-deg"):
            settings_mm = tuple(settings.device_settings(common, args.settings_deg))
    if args.optimize_settings is not None:
        k = check_count("--optimize-settings", args.optimize_settings, 1, MAX_OPTIMIZED_SETTINGS, "settings")
    engine.check_scheduler(args)
    config = AccommodationConfig(people=args.people, seed=args.seed, sex=args.sex, age_band=args.age_band,
                                 rom_sd=args.rom_sd, strength_fraction=args.strength_fraction, paretic=args.paretic,
                                 pd_correlation=args.pd_correlation, foot_length=args.foot_length,
                                 mounting=args.mounting, use_fraction=args.use_fraction,
                                 end_margin_deg=args.end_margin_deg, settings_mm=settings_mm,
                                 block_size=args.block_size, jobs=args.jobs, scheduler=args.scheduler)
    uncertainty = UncertaintyConfig(draws=args.uncertainty_draws, seed=args.uncertainty_seed)
    # the output directory after every other check: bad input writes nothing
    return config, k, uncertainty, prepare_out_dir(args.out, "--out")


def _pct(x) -> str:
    return f"{100 * x:.2f}"


def _print_summary(s: dict) -> None:
    lo, hi = s["share_ci95"]
    ulo, uhi = s["uncertainty"]["share_ci95"]
    swings = ", ".join(f"{st['swing_deg']:.2f}" for st in s["device"]["settings"])
    print(f"  device swing(s) {swings} deg: fits {s['fitted']} of {s['people']} people, "
          f"{_pct(s['share_fitted'])} % (model inputs {_pct(ulo)}-{_pct(uhi)} %; sampling {_pct(lo)}-{_pct(hi)} %)")
    print("  most sensitive to: " + ", ".join(f"{t['input']} {_pct(t['share_low'])}-{_pct(t['share_high'])} %"
                                               for t in s["uncertainty"]["tornado"][:3]))
    out = s["left_out"]
    print(f"  left out {_pct(out['share'])} %: " + ", ".join(f"{v.replace('_', ' ')} {_pct(d['share'])} %" for v, d in
                                                          out["by_reason"].items() if d["people"]))
    for g in s["by_group"]:
        glo, ghi = g["uncertainty_ci95"]
        print(f"  {g['sex']:6s} {g['age_band']}: {_pct(g['share_fitted'])} % of {g['people']} "
              f"(model inputs {_pct(glo)}-{_pct(ghi)} %)")


def _figures(out, acc, result) -> list:
    from .figures import plot_ankle_planes, plot_share_vs_swing
    from .run import setting_swings_deg
    from .uncertainty import share_curve

    cfg = acc.config
    curve = share_curve(SHARE_CURVE_DEG, {(g["sex"], g["age_band"]): g["people"] for g in result["by_group"]},
                        cfg.mounting, cfg.use_fraction, cfg.end_margin_deg, rom_sd=cfg.rom_sd,
                        pd_correlation=cfg.pd_correlation)
    marks = [("device", max(setting_swings_deg(cfg)), result)] if len(cfg.settings_mm) == 1 else []
    return [*plot_share_vs_swing(curve, marks, out / "share_vs_swing"),
            *plot_ankle_planes([("device", acc)], out / "left_out")]


def execute(args, prepared) -> int:
    from . import outputs
    from .run import optimize, run, summary, write_people_csv, write_summary

    config, k, uncertainty, out = prepared
    t0 = time.perf_counter()
    progress = not args.no_progress
    optimized = None
    if k is not None:
        optimized = optimize(config, k, args.candidate_step_deg, out, progress, args.min_hole_spacing_mm)
        if "failed" in optimized:
            return engine.report_errors("accommodation", optimized["failed"], optimized["candidates_dir"])
        acc = optimized["device_run"]
    else:
        acc = run(config, out, progress)
    if acc.failed:
        return engine.report_errors("accommodation", list(acc.failed), out)
    result = summary(acc, uncertainty)
    if optimized is not None:
        result["optimized"] = {kk: v for kk, v in optimized.items() if kk != "device_run"}
        outputs.write_settings_outputs(out, optimized)
        if optimized["rows"][-1]["fitted"] != result["fitted"]:
            print(f"ankle-design accommodation: error: the optimiser counts {optimized['rows'][-1]['fitted']} "
                  f"people fitted, the device's own check {result['fitted']}", file=sys.stderr)
            return 1
    paths = [write_people_csv(acc), write_summary(out, result)]
    paths += [] if args.no_figures else _figures(out, acc, result)
    if acc.reused_people:
        print(f"ankle-design accommodation: reused the finished records of {acc.reused_people} of "
              f"{config.people} people in {out / engine.RECORDS_DIR}", file=sys.stderr)
    if args.json:
        print(json.dumps(result, allow_nan=False))
        return 0
    o = acc.outcome
    blocks = f"{len(acc.cases)} block{'s' if len(acc.cases) != 1 else ''}"
    print(f"accommodation: {config.people} people in {blocks} ({o.ran} run, {o.reused} reused) on "
          f"{config.executor.describe()} in {time.perf_counter() - t0:.1f} s -> {out}/")
    _print_summary(result)
    if optimized is not None:
        for row in optimized["rows"]:
            print(f"  best {row['k']} setting(s) {', '.join(f'{s:.1f}' for s in row['swings_deg'])} deg: "
                  f"{100 * row['share_fitted']:.2f} % (at most {100 * row['upper_bound_share']:.2f} % with any swings; "
                  f"holes {', '.join(f'{d:.2f}' for d in row['hole_spacings_mm']) or '-'} mm apart)")
    print(f"  wrote {', '.join(str(p) for p in paths)}")
    return 0
