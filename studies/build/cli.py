"""`ankle-design build`: its options, the config they make, the checked build (every refusal
happens in ``prepare``, before anything is written) and the pack written. The pack's
writers (ezdxf, matplotlib) are imported only when a build runs, not for ``--help``."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from formulation.design import LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM

from ..design_options import add_load_arguments
from ..validate import UsageError, check_count, check_load, finite_float, naming, prepare_out_dir
from . import (DEFAULT_TRANSMISSION_DEG, MAX_ALLOWED_SWING_DEG, MAX_CHAIN_CENTRE_MM, MAX_CLEARANCE_POINTS,
               MAX_HANDLE_ARM_MM, MAX_SETTINGS, MIN_CHAIN_CENTRE_MM, MIN_CLEARANCE_POINTS, MIN_HANDLE_ARM_MM,
               BuildConfig, BuildRefused, build)

SOURCES = ("an `optimize --json` result, a cohort_device.json (`patients --settings-deg ... --out DIR`) or an "
           "`accommodation --json` result")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--design", nargs=4, type=finite_float, metavar=("R1", "R2", "R3", "R4"),
                        help="ground, crank, coupler, rocker, mm, a crank-rocker (default: the paper's "
                        f"{' '.join(f'{v:g}' for v in PAPER_LENGTHS_MM)})")
    source.add_argument("--from-json", metavar="FILE", help=f"{SOURCES}; a multi-setting device gets one crank hole "
                        "per setting")
    parser.add_argument("--settings-count", type=int, default=None, metavar="K",
                        help="with an `accommodation --optimize-settings` result: build its optimiser's best "
                        f"K-setting device (1..{MAX_SETTINGS}) instead of the result's device")
    parser.add_argument("--out", required=True, metavar="DIR", help="the pack's directory: drawings/*.dxf, "
                        "drawings.pdf, bom.csv, summary.json (and with the cad extra assembly.step, stl/*.stl); an "
                        "earlier pack there is replaced, any other non-empty directory refused")
    parser.add_argument("--tube", nargs=3, type=finite_float, metavar=("W", "H", "T"), default=None,
                        help="tube width (across the plane), height (in-plane depth) and wall, mm (default: the "
                        "lightest catalogue tube that passes the stress check)")
    add_load_arguments(parser)
    parser.add_argument("--allowed-deg", type=finite_float, default=1.0, metavar="DEG",
                        help=f"swing tolerance the hole spacing must hold, +-DEG, in (0, {MAX_ALLOWED_SWING_DEG:g}] "
                        "(default: %(default)s)")
    lo, hi = DEFAULT_TRANSMISSION_DEG
    parser.add_argument("--transmission-deg", nargs=2, type=finite_float, default=[lo, hi], metavar=("MIN", "MAX"),
                        help=f"transmission-angle limits the device must keep, deg, MIN in [0, 90], MAX in [90, 180] "
                        f"(default: {lo:g} {hi:g}, the optimiser's)")
    parser.add_argument("--allow-poor-transmission", action="store_true",
                        help="build a device whose transmission angle leaves the limits, printing its angles")
    parser.add_argument("--crank-deg", type=finite_float, default=0.0, metavar="DEG",
                        help="crank angle of the assembly model and sheet, deg, in [-360, 360] (default: %(default)s)")
    parser.add_argument("--chain-centre-mm", type=finite_float, default=300.0, metavar="MM",
                        help=f"the handle's shaft from O2, mm, in [{MIN_CHAIN_CENTRE_MM:g}, {MAX_CHAIN_CENTRE_MM:g}] "
                        "(default: %(default)s)")
    parser.add_argument("--handle-deg", type=finite_float, default=90.0, metavar="DEG",
                        help="direction of the handle's shaft from O2, deg from O2->O4, in [-360, 360] "
                        "(default: %(default)s, straight up)")
    parser.add_argument("--handle-arm-mm", type=finite_float, default=100.0, metavar="MM",
                        help=f"the handle's arm, shaft to grip, mm, in [{MIN_HANDLE_ARM_MM:g}, {MAX_HANDLE_ARM_MM:g}] "
                        "(default: %(default)s)")
    parser.add_argument("--layers", nargs=4, type=int, default=None, metavar=("G", "C", "K", "R"),
                        help="plane of ground (the frame, 0), crank, coupler, rocker (1..7); joined links in "
                        "different planes (default: chosen so that everything clears)")
    parser.add_argument("--points", type=int, default=1080, metavar="N",
                        help=f"crank angles of the clearance check, {MIN_CLEARANCE_POINTS}..{MAX_CLEARANCE_POINTS}, "
                        "plus the dead centres (default: %(default)s: the handle turns 3 times as fast)")
    parser.add_argument("--no-cad", action="store_true", help="the 2D pack only, even with build123d installed")
    parser.add_argument("--json", action="store_true", help="print summary.json")


def _read_json(path: str) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise UsageError(f"--from-json = {path!r}: cannot read it ({exc.strerror or type(exc).__name__}); expected "
                         f"{SOURCES}") from None
    except ValueError:
        raise UsageError(f"--from-json = {path!r}: not JSON; expected {SOURCES}") from None
    if not isinstance(data, dict):
        raise UsageError(f"--from-json = {path!r}: expected a JSON object")
    return data


def _numbers(path, what, values, count=None):
    ok = (isinstance(values, list) and (count is None or len(values) == count) and values
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values))
    if not ok:
        raise UsageError(f"--from-json = {path!r}: {what} = {values!r}: expected "
                         f"{count or 'some'} finite numbers, mm")
    return [float(v) for v in values]


def _cohort(path, d) -> dict:
    if d.get("success", True) is not True:
        raise UsageError(f"--from-json = {path!r}: success = {d.get('success')!r}: the cohort device is not verified "
                         "for every setting; build only a verified device")
    c = d["common_mm"] if isinstance(d["common_mm"], dict) else {}
    settings = d["settings"] if isinstance(d["settings"], list) else []
    common = _numbers(path, "common_mm", [c.get(k) for k in ("ground", "coupler", "rocker")], 3)
    cranks = _numbers(path, "settings[].crank_mm", [s.get("crank_mm") if isinstance(s, dict) else None
                                                    for s in settings])
    labels = tuple(f"{s.get('target_range_deg'):g} deg" if isinstance(s.get("target_range_deg"), (int, float))
                   else f"{v:g} mm" for s, v in zip(settings, cranks))
    load = (d.get("worst_case") or {}).get("load") or {}
    out = dict(ground_mm=common[0], crank_mm=tuple(cranks), coupler_mm=common[1], rocker_mm=common[2],
               setting_labels=labels, source=f"cohort device {Path(path).name}")
    if isinstance(load, dict) and {"force_n", "arm_m"} <= load.keys():
        out["load"] = (load["force_n"], 1000.0 * load["arm_m"], load.get("direction_deg", -90.0))
    return out


def _accommodation(path, d, count) -> dict:
    """The result's device (device.settings[].lengths_mm), or with ``count`` the optimiser's
    best device of that many settings (optimized.common_mm and rows[].cranks_mm)."""
    if count is None:
        settings = (d.get("device") or {}).get("settings")
        if not isinstance(settings, list) or not settings:
            raise UsageError(f"--from-json = {path!r}: device.settings = {settings!r}: expected the accommodation "
                             "device's settings, each with lengths_mm")
        lengths = [_numbers(path, f"device.settings[{k}].lengths_mm", s.get("lengths_mm") if isinstance(s, dict)
                            else None, 4) for k, s in enumerate(settings)]
        if len({(r[0], r[2], r[3]) for r in lengths}) != 1:
            raise UsageError(f"--from-json = {path!r}: device.settings: the settings' ground, coupler and rocker "
                             "differ; a device has one of each and one crank hole per setting")
        swings = [s.get("swing_deg") for s in settings]
        common, cranks = (lengths[0][0], lengths[0][2], lengths[0][3]), [r[1] for r in lengths]
    else:
        opt = d.get("optimized") or {}
        rows = {r.get("k"): r for r in opt.get("rows") or [] if isinstance(r, dict)}
        if count not in rows:
            raise UsageError(f"--settings-count = {count}: the result's optimiser has devices of "
                             f"{sorted(k for k in rows if isinstance(k, int)) or 'no'} settings (run "
                             "`accommodation --optimize-settings K --json`)")
        verified = opt.get("verified_settings")
        if isinstance(verified, list) and len(verified) == max(rows) and verified[count - 1] is not True:
            raise UsageError(f"--from-json = {path!r}: optimized.verified_settings[{count - 1}] = "
                             f"{verified[count - 1]!r}: that device is not verified")
        common = _numbers(path, "optimized.common_mm", opt.get("common_mm"), 3)
        cranks = _numbers(path, f"optimized.rows[k={count}].cranks_mm", rows[count].get("cranks_mm"), count)
        swings = rows[count].get("swings_deg") or []
    labels = tuple(f"{v:g} deg" if isinstance(v, (int, float)) and not isinstance(v, bool) else f"{c:g} mm"
                   for v, c in zip(list(swings) + [None] * len(cranks), cranks))
    return dict(ground_mm=common[0], crank_mm=tuple(cranks), coupler_mm=common[1], rocker_mm=common[2],
                setting_labels=labels, source=f"accommodation device {Path(path).name}")


def lengths_from_json(path: str, settings_count: int | None = None) -> dict:
    """BuildConfig fields from an optimize result (``lengths_mm``, ``success``), a cohort
    device (``common_mm``, ``settings[].crank_mm``, ``worst_case.load``) or an
    accommodation result (``device.settings[].lengths_mm``, or ``optimized``)."""
    d = _read_json(path)
    if settings_count is not None and "device" not in d:
        raise UsageError(f"--settings-count = {settings_count}: only for an `accommodation --optimize-settings` "
                         "result")
    if "common_mm" in d and "settings" in d:
        return _cohort(path, d)
    if "device" in d and ("optimized" in d or "people" in d):
        return _accommodation(path, d, settings_count)
    if "lengths_mm" in d:
        r = _numbers(path, "lengths_mm", d["lengths_mm"], 4)
        if d.get("success") is not True:
            raise UsageError(f"--from-json = {path!r}: success = {d.get('success')!r}: the result is not a verified "
                             "optimum; build only from a successful `optimize --json`")
        return dict(ground_mm=r[0], crank_mm=(r[1],), coupler_mm=r[2], rocker_mm=r[3],
                    source=f"optimize result {Path(path).name}")
    raise UsageError(f"--from-json = {path!r}: not {SOURCES} (no lengths_mm, common_mm and settings, or device)")


def _given(args, option: str) -> bool:
    return any(a == option or a.startswith(option + "=") for a in getattr(args, "_argv", []))


def prepare(args):
    """Every check and the whole build (module docstring); returns (config, build)."""
    check_count("--points", args.points, MIN_CLEARANCE_POINTS, MAX_CLEARANCE_POINTS)
    if args.settings_count is not None:
        check_count("--settings-count", args.settings_count, 1, MAX_SETTINGS)
        if args.from_json is None:
            raise UsageError(f"--settings-count = {args.settings_count}: only with --from-json and an "
                             "`accommodation --optimize-settings` result")
    check_load(args.load, args.load_arm)
    if args.from_json is not None:
        fields = lengths_from_json(args.from_json, args.settings_count)
    else:
        r = args.design or list(PAPER_LENGTHS_MM)
        fields = dict(ground_mm=r[0], crank_mm=(r[1],), coupler_mm=r[2], rocker_mm=r[3],
                      source="design" if args.design else "the paper's design")
    force, arm, direction = fields.pop("load", (args.load, args.load_arm, args.load_direction))
    force = args.load if _given(args, "--load") else force
    arm = args.load_arm if _given(args, "--load-arm") else arm
    direction = args.load_direction if _given(args, "--load-direction") else direction
    option = "--from-json" if args.from_json is not None else "--design"
    try:
        config = BuildConfig(**fields, load_n=force, load_arm_mm=arm, load_direction_deg=direction,
                             tube_mm=tuple(args.tube) if args.tube else None, allowed_swing_deg=args.allowed_deg,
                             crank_deg=args.crank_deg, chain_centre_mm=args.chain_centre_mm,
                             layers=tuple(args.layers) if args.layers is not None else None,
                             clearance_points=args.points, transmission_deg=tuple(args.transmission_deg),
                             allow_poor_transmission=args.allow_poor_transmission, handle_deg=args.handle_deg,
                             handle_arm_mm=args.handle_arm_mm)
    except BuildRefused:
        raise
    except ValueError as exc:
        names = {"tube_mm": "--tube", "allowed_swing_deg": "--allowed-deg", "crank_deg": "--crank-deg",
                 "chain_centre_mm": "--chain-centre-mm", "layers": "--layers", "clearance_points": "--points",
                 "transmission_deg": "--transmission-deg", "handle_deg": "--handle-deg",
                 "handle_arm_mm": "--handle-arm-mm"}
        field = str(exc).split(" ", 1)[0].split(".")[-1]
        raise UsageError(f"{names.get(field, option)}: {exc}") from None
    for k in range(len(config.crank_mm)):  # name the option that gave a linkage that cannot turn
        lengths = config.lengths_mm(k)
        given = args.from_json if args.from_json is not None else " ".join(f"{v:g}" for v in lengths)
        with naming(f"{option} = {given}" + (f" (crank setting {config.label(k)})" if len(config.crank_mm) > 1 else "")):
            require_crank_rocker(LinkLengths.from_mm(*lengths))
    from .outputs import replaceable  # ezdxf and matplotlib: only when building

    checked = build(config)  # every refusal of the device, before the directory is touched
    why = replaceable(args.out)
    if why:
        raise UsageError(f"--out = {args.out!r}: {why}; expected a new or empty directory or an earlier pack")
    prepare_out_dir(args.out)  # last: a path under a file, or one that cannot be created
    return config, checked


def execute(args, prepared) -> int:
    from .outputs import CAD_HINT, pack_files, summary, write_pack

    config, checked = prepared
    files, cad = pack_files(checked, cad=not args.no_cad)
    out = write_pack(files, args.out)
    lo, hi = config.transmission_deg
    angles = "; ".join(f"{label}: {a[0]:.1f}..{a[1]:.1f} deg" for label, a in zip(checked.labels,
                                                                                  checked.transmission_deg))
    poor = any(a[0] < lo or a[1] > hi for a in checked.transmission_deg)
    warning = f"transmission {angles}: OUTSIDE the limits {lo:g}..{hi:g} deg (--allow-poor-transmission)"
    if args.json:
        if poor:
            print(warning, file=sys.stderr)
        print(json.dumps(summary(checked, cad), allow_nan=False))
        return 0
    s = checked.sizes
    print(f"build: {len(files)} files -> {out}/")
    if poor:
        print(warning)
    r1, _, r3, r4 = checked.lengths[0]
    cranks = "/".join(f"{r[1]:g}" for r in checked.lengths)
    print(f"device       {r1:g} / {cranks} / {r3:g} / {r4:g} mm (rounded to 0.1 mm), swing "
          f"{', '.join(f'{v:.2f}' for v in checked.swing_deg)} deg, transmission {angles}")
    print(f"section      {s.width:g} x {s.height:g} x {s.wall:g} mm ({checked.section_source}), max stress "
          f"{checked.stress['max_stress_mpa']:.2f} MPa; hole spacing +-{checked.drawing_tolerance_mm:.2f} mm for "
          f"+-{config.allowed_swing_deg:g} deg")
    pins = ", ".join(f"{j} d{p.d:g}" for j, p in s.pins.items())
    shafts = ", ".join(f"{j} d{v.d:g} in {v.bearing[0]}" for j, v in s.shafts.items())
    worst = max(checked.checks, key=lambda r: r["utilisation"])
    print(f"joints       pins {pins}; shafts {shafts}; most used: {worst['part']} {worst['check']} "
          f"{worst['utilisation']:.2f}")
    st = checked.stack.describe()
    least = min((p for p in checked.pairs if not p["touching"]), key=lambda p: p["min_gap_mm"], default=None)
    gap = f"least running gap {least['min_gap_mm']:.2f} mm ({least['a']} / {least['b']})" if least else ""
    print(f"clearance    planes {', '.join(f'{n} {p}' for n, p in st['planes'].items())}; every pair clear over "
          f"{config.clearance_points} crank angles + dead centres; {gap}")
    if cad.get("written"):
        print(f"3D           {', '.join(f for f in cad['files'] if not f.startswith('stl/'))} ({cad['solids']} solids) "
              f"and {sum(f.startswith('stl/') for f in cad['files'])} STL")
    else:
        print(f"3D skipped   {cad['reason']}" + ("" if "install" in cad["reason"] or args.no_cad else f" ({CAD_HINT})"))
    return 0
