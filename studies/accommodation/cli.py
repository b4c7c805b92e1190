"""``ankle-design accommodation``: who in a population a device fits, and the K crank settings
that fit the most people. Its options are generated (:mod:`studies.command`) from the fields of
:class:`AccommodationRequest`: the study's own config's (:class:`AccommodationConfig`), the
optimiser's, the uncertainty's (:class:`UncertaintyConfig`), each checked there once.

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

import dataclasses
import json
import sys
import time
from dataclasses import dataclass, field

from formulation.design import MIN_CRANK_HOLE_SPACING_MM

from .. import engine
from ..command import Command, Option, cli, nested
from ..validate import check_count, finite_float
from . import settings
from .study import AccommodationConfig
from .uncertainty import UncertaintyConfig

MAX_OPTIMIZED_SETTINGS = 5
SHARE_CURVE_DEG = tuple(float(v) for v in range(0, 101, 2))  # share_vs_swing: one-setting devices of 0..100 deg


@dataclass(frozen=True)
class AccommodationRequest(AccommodationConfig):
    """What ``ankle-design accommodation`` runs: the people and the device (the fields of
    :class:`AccommodationConfig`, :attr:`study`), and with ``optimize_settings`` K the
    optimiser's best 1..K settings of the device's common linkage (its candidates
    ``candidate_step_deg`` apart, crank holes at least ``min_hole_spacing_mm`` apart), the
    share's interval over the model's uncertain inputs (``uncertainty``), and the figures.
    Validated on construction; the fields' metadata are the command's options."""

    optimize_settings: int | None = field(default=None, metadata=cli(Option(
        "--optimize-settings", f"find the 1..K settings (K in 1..{MAX_OPTIMIZED_SETTINGS}) of the --design's common "
        "linkage that fit the most people", metavar="K", type=int, group="device")))
    candidate_step_deg: float = field(default=settings.CANDIDATE_STEP_DEG, metadata=cli(Option(
        "--candidate-step-deg", "spacing of the optimiser's candidate swings, deg, in [0.01, 5] (default: {default})",
        type=finite_float)))
    min_hole_spacing_mm: float = field(default=MIN_CRANK_HOLE_SPACING_MM, metadata=cli(Option(
        "--min-hole-spacing-mm", "the optimiser keeps its crank holes at least this far apart, mm, in [0, 100] "
        "(default: {default}, the build pack's minimum)", type=finite_float)))
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig, metadata=nested())
    figures: bool = field(default=True, metadata=cli(Option(
        "--no-figures", "write no figures, only the tables, people.csv and accommodation.json (faster for batches "
        "of runs)", const=False)))

    def __post_init__(self):
        super().__post_init__()
        k = self.optimize_settings
        if k is not None:
            check_count("optimize_settings", k, 1, MAX_OPTIMIZED_SETTINGS)
            if len(self.settings_mm) != 1:
                raise ValueError(f"optimize_settings = {k!r}: expected a device of one setting, whose common "
                                 f"linkage the optimiser sets (settings_mm has {len(self.settings_mm)})")
        for name, lo, hi in (("candidate_step_deg", 0.01, 5.0), ("min_hole_spacing_mm", 0.0, 100.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                raise ValueError(f"{name} = {v!r}: expected a finite number in [{lo:g}, {hi:g}]")
        if not isinstance(self.uncertainty, UncertaintyConfig):
            raise ValueError(f"uncertainty = {self.uncertainty!r}: expected an UncertaintyConfig")
        if not isinstance(self.figures, bool):
            raise ValueError(f"figures = {self.figures!r}: expected true or false")

    @property
    def study(self) -> AccommodationConfig:
        """The study's own config: what its records depend on."""
        return AccommodationConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(AccommodationConfig)})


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

    request, out = prepared
    config, k = request.study, request.optimize_settings
    t0 = time.perf_counter()
    progress = not args.no_progress
    optimized = None
    if k is not None:
        optimized = optimize(config, k, request.candidate_step_deg, out, progress, request.min_hole_spacing_mm)
        if "failed" in optimized:
            return engine.report_errors("accommodation", optimized["failed"], optimized["candidates_dir"])
        acc = optimized["device_run"]
    else:
        acc = run(config, out, progress)
    if acc.failed:
        return engine.report_errors("accommodation", list(acc.failed), out)
    result = summary(acc, request.uncertainty)
    if optimized is not None:
        result["optimized"] = {kk: v for kk, v in optimized.items() if kk != "device_run"}
        outputs.write_settings_outputs(out, optimized)
        if optimized["rows"][-1]["fitted"] != result["fitted"]:
            print(f"ankle-design accommodation: error: the optimiser counts {optimized['rows'][-1]['fitted']} "
                  f"people fitted, the device's own check {result['fitted']}", file=sys.stderr)
            return 1
    paths = [write_people_csv(acc), write_summary(out, result)]
    paths += _figures(out, acc, result) if request.figures else []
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


COMMAND = Command(
    AccommodationRequest, execute=execute, out=None, out_required=True,
    out_help="output directory; records in DIR/records/", json_help="print the summary as one JSON object",
    order=("--people", "--seed", "--sex", "--age-band", "--rom-sd", "--strength-fraction", "--paretic",
           "--foot-length", "--pd-correlation", "--mounting", "--use-fraction", "--end-margin-deg", "--settings-deg",
           "--optimize-settings", "--design", "--candidate-step-deg", "--min-hole-spacing-mm", "--uncertainty-draws",
           "--uncertainty-seed", "--block-size", "--out", "--json", "--no-figures", "--jobs", "--no-progress"))
prepare = COMMAND.prepare  # (AccommodationRequest, the output directory): every check, then the directory
