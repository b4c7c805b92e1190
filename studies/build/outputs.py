"""The build pack: its files made in memory (:func:`pack_files`), written into a directory
whole or not at all (:func:`write_pack`), or zipped for a download (:func:`pack_zip`).

:func:`write_pack` writes every file into a temporary sibling of the target directory and
renames it into place only when all are written; an earlier build pack in the target (one
holding ``summary.json`` with ``"pack": "ankle-design build"``) is replaced, any other
non-empty directory is refused. The same config makes the same bytes.
"""
from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from solvers.json_data import jsonable
from ..reporting.csv_tables import csv_text
from .bom import BOM_COLUMNS, bom_rows, csv_rows
from .clearance import extent
from .drawings import REVISION, made_keys, part_drawing
from .dxf_parts import part_dxf_text
from .sheets import drawings_pdf
from .stack import MIN_RUNNING_CLEARANCE_MM

PACK_MARK = "ankle-design build"
ZIP_DATE = (2000, 1, 1, 0, 0, 0)  # fixed member times: the same pack, the same zip
CAD_HINT = "pip install 'ankle-rehab-design[cad]'"


def drawing_file(drawing) -> str:
    return f"drawings/{drawing.number.rsplit('-', 1)[1]}-{drawing.key.replace(' ', '-')}.dxf"


def footprint(build) -> dict:
    """The box every solid reaches over one turn of every setting, mm."""
    spans = [extent(build.solids, p) for p in build.poses]
    return {axis: [min(s[k][0] for s in spans), max(s[k][1] for s in spans)] for k, axis in enumerate("xyz")}


def clearance_summary(build) -> dict:
    running = [p for p in build.pairs if not p["touching"]]
    least = min(running, key=lambda p: p["min_gap_mm"], default=None)
    return {"points": build.config.clearance_points, "min_running_clearance_mm": MIN_RUNNING_CLEARANCE_MM,
            "candidates_tried": build.candidates_tried, "near_pairs": list(build.pairs),
            "least_running_gap": least, "touching_pairs": sum(p["touching"] for p in build.pairs), "collides": False}


def summary(build, cad: dict | None, bom=None, drawings=None) -> dict:
    """summary.json: the device, its parts and checks, the stack, the clearance, the BOM with
    the solids of each row, the drawings' holes, and what the 3D step did."""
    c, s = build.config, build.sizes
    bom = bom if bom is not None else bom_rows(build)
    drawings = drawings if drawings is not None else [part_drawing(build, k) for k in made_keys(build)]
    return jsonable({
        "pack": PACK_MARK, "source": c.source,
        "lengths_mm": {"ground": build.lengths[0][0], "crank": [r[1] for r in build.lengths],
                       "coupler": build.lengths[0][2], "rocker": build.lengths[0][3]},
        "given_lengths_mm": [list(c.lengths_mm(k)) for k in range(len(c.crank_mm))],
        "settings": list(build.labels), "swing_deg": list(build.swing_deg),
        "design_swing_deg": list(build.design_swing_deg),
        "transmission_angle_deg": [list(a) for a in build.transmission_deg],
        "transmission_limits_deg": list(c.transmission_deg), "allow_poor_transmission": c.allow_poor_transmission,
        "peak_crank_torque_nm": list(build.peak_torque_nm),
        "load": {"force_n": c.load_n, "arm_mm": c.load_arm_mm, "direction_deg": c.load_direction_deg},
        "section_mm": {"width": s.width, "height": s.height, "wall": s.wall, "source": build.section_source},
        "max_stress_mpa": build.stress["max_stress_mpa"], "material": build.designs[0].material.name,
        "safety_factor": build.designs[0].safety_factor,
        "hole_spacing_tolerance_mm": build.drawing_tolerance_mm, "allowed_swing_deg": c.allowed_swing_deg,
        "tolerance_budget": build.tolerance, "forces_n": {k: v for k, v in build.forces.items() if k != "T_by_setting"},
        "pins": {j: {"d_mm": p.d, "bushing": p.bushing[0], "washer": p.washer[0], "split_pin": p.split_pin[0]}
                 for j, p in s.pins.items()},
        "shafts": {j: {"d_mm": v.d, "bearing": v.bearing[0], "dowel_mm": v.dowel_d} for j, v in s.shafts.items()},
        "frame_thickness_mm": s.frame_thickness,
        "drive": {"hand_mm": list(s.drive.hand), "idler_mm": list(s.drive.idler), "chain_links": s.drive.chain_links,
                  "loop_mm": s.drive.loop_mm, "ratio": s.drive.ratio, "handle_arm_mm": s.arm_length},
        "stack": build.stack.describe(), "utilisation": list(build.checks),
        "clearance": clearance_summary(build), "footprint_mm": footprint(build), "crank_deg": c.crank_deg,
        "bom": bom, "drawings": {d.key: {"number": d.number, "revision": REVISION, "file": drawing_file(d),
                                         "views": [{"name": v.name, "axis": v.axis, "mapping": v.mapping}
                                                   for v in d.views],
                                         "holes": list(d.holes)} for d in drawings},
        "cad": cad or {"written": False, "reason": "not asked"},
    }, private=False)


def pack_files(build, cad: bool = True) -> tuple[dict, dict]:
    """({relative path: bytes}, the 3D step's report): drawings/*.dxf, drawings.pdf, bom.csv,
    with ``cad`` and build123d the STEP and STL files, and summary.json last."""
    bom = bom_rows(build)
    by_key = {r["part"]: r for r in bom}
    drawings = [part_drawing(build, k) for k in made_keys(build)]
    files = {}
    for d in drawings:
        row = by_key[d.key]
        title = [f"{d.number} rev {REVISION}  {d.key}  qty {row['quantity']}",
                 f"material {row['material']}; stock {row['size_mm']}" +
                 (f", cut {row['cut_length_mm']:g} mm" if row["cut_length_mm"] else ""),
                 "scale 1:1 in model space, mm; first-angle projection (ISO 128-30); general tolerance ISO 2768-m"]
        if d.pivots:
            title.append(f"pivot spacing +-{build.drawing_tolerance_mm:.2f} mm keeps the swing within "
                         f"+-{build.config.allowed_swing_deg:g} deg")
        files[drawing_file(d)] = part_dxf_text(build, d, title).encode()
    files["drawings.pdf"] = drawings_pdf(build, bom)
    files["bom.csv"] = csv_text(csv_rows(bom), BOM_COLUMNS).encode()
    report = {"written": False, "reason": "not asked (2D pack only)"}
    if cad:
        from .cad import cad_available, cad_files

        if cad_available():
            solids, report = cad_files(build)
            files.update(solids)
        else:
            report = {"written": False, "reason": f"build123d is not installed; for the 3D files: {CAD_HINT}"}
    files["summary.json"] = (json.dumps(summary(build, report, bom, drawings), indent=1, allow_nan=False) + "\n").encode()
    return files, report


def write_pack(files: dict, out_dir) -> Path:
    """``files`` written under ``out_dir``, whole or not at all (module docstring)."""
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        for rel, data in files.items():
            path = stage / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        os.chmod(stage, 0o755)
        if out.exists():
            old = out.parent / f".{out.name}.replaced-{os.getpid()}"
            os.replace(out, old)
            os.replace(stage, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, out)
    except BaseException:
        with contextlib.suppress(OSError):
            shutil.rmtree(stage)
        raise
    return out


def replaceable(out_dir) -> str | None:
    """Why ``out_dir`` may not receive a pack (a file, a non-empty directory that is not an
    earlier build pack), or None."""
    out = Path(out_dir)
    if not out.exists():
        return None
    if not out.is_dir():
        return "exists and is not a directory"
    if not any(out.iterdir()):
        return None
    try:
        if json.loads((out / "summary.json").read_text(encoding="utf-8")).get("pack") == PACK_MARK:
            return None
    except (OSError, ValueError, AttributeError):
        pass
    return "is a non-empty directory that is not an earlier build pack (it would be replaced)"


def pack_zip(files: dict, folder: str = "build") -> bytes:
    """The pack as a zip (in memory; fixed member times, so the same pack, the same bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for rel, data in files.items():
            info = zipfile.ZipInfo(f"{folder}/{rel}", date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, data)
    return buf.getvalue()
