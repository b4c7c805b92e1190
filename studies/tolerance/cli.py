"""`ankle-design tolerance`: its options, generated from ToleranceConfig's fields
(:mod:`studies.command`), and the result printed as text or one JSON object (and written
with ``--out``). Exit codes: 0 done; 1 the as-built lengths of a measured swing (Table 2's
mean, the volunteer's) could not be identified from the design (its Gauss-Newton left the
crank-rocker region or hit its iteration limit); 2 bad input."""
from __future__ import annotations

import json

from .. import engine
from ..command import Command
from . import LINK_NAMES, ToleranceConfig, run
from .outputs import write_outputs


def _text(r: dict) -> str:
    lines = [f"lengths r1..r4        {' / '.join(f'{v:g}' for v in r['lengths_mm'])} mm, swing "
             f"{r['nominal']['rocker_range']:.4f} deg"]
    g = r["sensitivity_deg_per_mm"]
    lines.append("d swing / d r1..r4    " + ", ".join(f"{v:+.4f}" for v in g) + " deg/mm")
    b = r["tolerance_budget_mm"]
    lines.append(f"budget for +-{b['allowed']:g} deg    every link +-{b['equal_mm']:.3f} mm (worst case); "
                 "alone " + ", ".join(f"{n} +-{v:.3f}" for n, v in zip(LINK_NAMES, b["per_link_mm"])) + " mm")
    c = r["config"]
    lines.append(f"Monte Carlo           {c['samples']} samples, {c['distribution']} +-"
                 f"{'/'.join(f'{t:g}' for t in c['tolerance_mm'])} mm, clearance {c['clearance_mm']:g} mm, seed {c['seed']}")
    lines.append(f"swing                 {r['range_mean_deg']:.4f} +- {r['range_std_deg']:.4f} deg "
                 f"(first order {r['first_order_mean_deg']:.4f} +- {r['first_order_std_deg']:.4f})")
    for key, name, unit in (("transmission_min", "transmission min", "deg"),
                            ("transmission_max", "transmission max", "deg"), ("peak_torque", "peak torque", "N m")):
        s = r[key]
        lines.append(f"{name:<22}{s['mean']:.4f} +- {s['std']:.4f} {unit} (first order std {s['first_order_std']:.4f})")
    lines.append(f"P(swing >= {r['measured_range_deg']:.2f} deg) {r['p_range_at_least_measured']:.4g} "
                 f"(95 % {r['p_range_at_least_measured_ci95'][0]:.2g}..{r['p_range_at_least_measured_ci95'][1]:.2g})")
    for cl in r["classes"]:
        lines.append(f"  class +-{cl['tolerance_mm']:<4g} mm       swing {cl['range_mean_deg']:.3f} +- "
                     f"{cl['range_std_deg']:.3f} deg, worst case {cl['worst_case_range_deg']:.2f}, "
                     f"P(>= measured) {cl['p_range_at_least_measured']:.4g}")
    for key, what in (("as_built", "as built (84.00 deg)"), ("volunteer", "volunteer (69.14 deg)")):
        a = r[key]
        if not a["success"]:
            lines.append(f"{what:<22}not identified: {a['message']}")
            continue
        lines.append(f"{what:<22}change " + ", ".join(f"{v:+.3f}" for v in a["change_mm"]) + " mm -> "
                     f"{a['rocker_range_deg']:.4f} deg; one link alone: "
                     + ", ".join(f"{n} {v:+.2f}" if v is not None else f"{n} unreachable" for n, v in
                                 a["single_link_change_mm"].items()) + " mm")
    return "\n".join(lines)


def execute(args, prepared) -> int:
    config, out = prepared
    result = run(config, out, progress=not args.no_progress)
    if out is not None:
        write_outputs(result, config, out)
    print(json.dumps(result, allow_nan=False) if args.json else _text(result))
    failed = [key for key in ("as_built", "volunteer") if not result[key]["success"]]
    return engine.report_failures("tolerance", "identifications of a measured swing failed", failed,
                                  "their message in the output")


COMMAND = Command(
    ToleranceConfig, execute=execute, json_help="print one JSON object",
    out_help="write tolerance.json, samples.csv and swing_histogram.png/.pdf here, with one record per part of "
    "the study under DIR/records (a rerun reuses them)",
    order=("--lengths", "--samples", "--tolerance-mm", "--distribution", "--clearance-mm", "--allowed-deg", "--seed",
           "--load", "--out", "--json"))
