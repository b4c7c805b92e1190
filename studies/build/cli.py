"""`ankle-design build`: its options, generated (:mod:`studies.command`) from the fields of
:class:`BuildRequest` (the device: ``--design`` or ``--from-json`` with ``--settings-count``)
and of :class:`studies.build.BuildConfig` (the section, load, handle, layers, ...), each value
checked once by those configs; the checked build (every refusal happens in ``prepare``, before
anything is written) and the pack written. The pack's writers (ezdxf, matplotlib) are
imported only when a build runs, not for ``--help``."""
from __future__ import annotations

import dataclasses
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from formulation.design import LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM

from ..command import Command, Option, cli
from ..validate import FieldError, UsageError, check_count, finite_float, naming
from . import MAX_SETTINGS, BuildConfig, build

SOURCES = ("an `optimize --json` result, a cohort_device.json (`patients --settings-deg ... --out DIR`) or an "
           "`accommodation --json` result")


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
        out.update(load_n=load["force_n"], load_arm_mm=1000.0 * load["arm_m"],
                   load_direction_deg=load.get("direction_deg", -90.0))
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


def _design(lengths_mm, current) -> dict:
    """``--design R1 R2 R3 R4``: one setting of those lengths."""
    r1, r2, r3, r4 = lengths_mm
    return dict(ground_mm=r1, crank_mm=(r2,), coupler_mm=r3, rocker_mm=r4, source="design")


def _from_json(path, current) -> dict:
    """``--from-json FILE``: the device of the file (its load too, a cohort device's; a load
    option given wins, being parsed after), of ``--settings-count``'s settings when given."""
    return {**lengths_from_json(path, current["settings_count"]), "from_json": path}


@dataclass(frozen=True)
class BuildRequest(BuildConfig):
    """What ``ankle-design build`` builds: a :class:`BuildConfig` (:attr:`build_config`) whose
    device is the paper's, ``--design``'s or that of a result file (``from_json``; with
    ``settings_count`` K an accommodation optimiser's best K-setting device), and whether
    the 3D files are written (``cad``). Validated on construction."""

    # the device's options first: --settings-count before --from-json, which reads it
    ground_mm: float = field(default=BuildConfig.ground_mm, metadata=cli(
        Option("--design", "ground, crank, coupler, rocker, mm, a crank-rocker (default: the paper's "
               f"{' '.join(f'{v:g}' for v in PAPER_LENGTHS_MM)})", metavar=("R1", "R2", "R3", "R4"), nargs=4,
               type=finite_float, parse=_design, group="source"),
        Option("--settings-count", "with an `accommodation --optimize-settings` result: build its optimiser's best "
               f"K-setting device (1..{MAX_SETTINGS}) instead of the result's device", metavar="K", type=int,
               parse=lambda k, current: {"settings_count": k}),
        Option("--from-json", f"{SOURCES}; a multi-setting device gets one crank hole per setting", metavar="FILE",
               parse=_from_json, group="source")))
    source: str = "the paper's design"
    settings_count: int | None = None
    from_json: str | None = None
    cad: bool = field(default=True, metadata=cli(Option(
        "--no-cad", "the 2D pack only, even with build123d installed", const=False)))

    def __post_init__(self):
        super().__post_init__()
        k = self.settings_count
        if k is not None:
            check_count("settings_count", k, 1, MAX_SETTINGS)
            if self.from_json is None:
                raise FieldError(f"settings_count = {k!r}: only with from_json, an `accommodation "
                                 "--optimize-settings` result", "settings_count",
                                 f"{{option}} = {k}: only with --from-json and an `accommodation --optimize-settings` "
                                 "result")
        if not isinstance(self.cad, bool):
            raise ValueError(f"cad = {self.cad!r}: expected true or false")

    @property
    def build_config(self) -> BuildConfig:
        """The build's own config: what the pack depends on."""
        return BuildConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(BuildConfig)})


def check(request: BuildRequest, args):
    """The whole build (every refusal of the device, the option that gave a linkage that
    cannot turn named), then whether ``--out`` may take the pack; the checked build."""
    config = request.build_config
    option = "--from-json" if request.from_json is not None else "--design"
    for k in range(len(config.crank_mm)):
        lengths = config.lengths_mm(k)
        given = request.from_json if request.from_json is not None else " ".join(f"{v:g}" for v in lengths)
        with naming(f"{option} = {given}" + (f" (crank setting {config.label(k)})" if len(config.crank_mm) > 1 else "")):
            require_crank_rocker(LinkLengths.from_mm(*lengths))
    from .outputs import replaceable  # ezdxf and matplotlib: only when building

    checked = build(config)  # every refusal of the device, before the directory is touched
    why = replaceable(args.out)
    if why:
        raise UsageError(f"--out = {args.out!r}: {why}; expected a new or empty directory or an earlier pack")
    return checked


def execute(args, prepared) -> int:
    from .outputs import CAD_HINT, pack_files, summary, write_pack

    request, checked = prepared
    config = request.build_config
    files, cad = pack_files(checked, cad=request.cad)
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
        hint = "" if "install" in cad["reason"] or not request.cad else f" ({CAD_HINT})"
        print(f"3D skipped   {cad['reason']}{hint}")
    return 0


COMMAND = Command(
    BuildRequest, execute=execute, check=check, out=None, out_required=True, progress=False,
    json_help="print summary.json",
    out_help="the pack's directory: drawings/*.dxf, drawings.pdf, bom.csv, summary.json (and with the cad extra "
    "assembly.step, stl/*.stl); an earlier pack there is replaced, any other non-empty directory refused",
    order=("--design", "--from-json", "--settings-count", "--out", "--tube", "--load", "--load-arm",
           "--load-direction", "--allowed-deg", "--transmission-deg", "--allow-poor-transmission", "--crank-deg",
           "--chain-centre-mm", "--handle-deg", "--handle-arm-mm", "--layers", "--points", "--no-cad", "--json"))
prepare = COMMAND.prepare  # (BuildRequest, the checked build): every check, then the directory
