"""The 3D part of the build pack (the ``cad`` extra, build123d over OCP; in the ``test`` extra,
so CI runs these), checked independently of the 2.5D clearance check:

* the STEP read back holds one solid per BOM piece, each labelled as the BOM row lists it;
* each link's volume is the closed form: section area x cut length - its holes;
* every pair of solids has zero common volume at 72 crank angles (5 deg apart): the STEP's
  solids moved from their pose at --crank-deg to each angle by this file's own kinematics
  (the law of cosines, the handle at three times the crank's angle), and OCP's boolean
  common of every two whose boxes meet;
* the command without build123d, in a fresh interpreter, writes the 2D pack and says how to
  get the 3D one."""
import math
import struct
import subprocess
import sys

import numpy as np
import pytest

from studies.build import BuildConfig, build
from studies.build.bom import bom_rows
from studies.build.cad import cad_files, common_volume_mm3

PAPER = (280.0, 104.0, 235.0, 164.0)
W, H, T = 10.0, 20.0, 1.5  # the stress sizing's tube for the paper load
CRANK_DEG = 30.0
HAND = (0.0, 300.0)


@pytest.fixture(scope="module")
def cad(tmp_path_factory):
    # build123d (in the test extra: never skipped) is imported by the tests that use it, not at
    # collection: its 5-6 s of import would be paid by every xdist worker
    import build123d

    b = build(BuildConfig(crank_deg=CRANK_DEG, clearance_points=360))
    files, report = cad_files(b)
    out = tmp_path_factory.mktemp("cad")
    for rel, data in files.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_bytes(data)
    shape = build123d.import_step(out / "assembly.step")
    solids = {c.label: c for c in shape.children}
    return {"out": out, "report": report, "build": b, "files": files, "solids": solids}


def test_the_step_holds_every_part_of_the_bom(cad):
    rows = bom_rows(cad["build"])
    labels = sorted(cad["solids"])
    assert labels == sorted(name.replace(" ", "_") for r in rows for name in r["solids"])
    assert sum(r["quantity"] for r in rows) == len(labels) == cad["report"]["solids"]
    import build123d

    assert all(isinstance(s, build123d.Solid) for s in cad["solids"].values())


@pytest.mark.parametrize("link, holes, cross", [("crank", (10.0, 8.0), (3.0,)), ("coupler", (8.0, 8.0), ()),
                                                ("rocker", (10.0, 8.0), (3.0, 5.5, 5.5))])
def test_link_volumes_are_area_times_length_minus_holes(cad, link, holes, cross):
    """A L - (2 walls x t x pi D^2 / 4) per hole across the width and per hole through the
    depth, the tube open at its ends; the cut length span + 2 max(2 D, h/2)."""
    span = PAPER[("crank", "coupler", "rocker").index(link) + 1]
    length = span + 2 * math.ceil(max(2 * max(holes), H / 2))
    area = W * H - (W - 2 * T) * (H - 2 * T)
    want = area * length - sum(2 * T * math.pi * d**2 / 4 for d in holes + cross)
    assert cad["solids"][link].volume == pytest.approx(want, rel=1e-6)


def poses(theta_deg: float) -> dict:
    """{body: (x, y, angle deg)} at a crank angle, by the law of cosines (B on the left of
    A -> O4, the assembly the build uses)."""
    r1, r2, r3, r4 = PAPER
    t = math.radians(theta_deg)
    a = np.array([r2 * math.cos(t), r2 * math.sin(t)])
    o4 = np.array([r1, 0.0])
    d = np.linalg.norm(o4 - a)
    along = (r3**2 - r4**2 + d**2) / (2 * d)
    e = (o4 - a) / d
    b = a + along * e + math.sqrt(r3**2 - along**2) * np.array([-e[1], e[0]])
    return {"frame": (0.0, 0.0, 0.0), "crank": (0.0, 0.0, theta_deg),
            "coupler": (*a, math.degrees(math.atan2(*(b - a)[::-1]))),
            "rocker": (*o4, math.degrees(math.atan2(*(b - o4)[::-1]))), "handle": (*HAND, 3 * theta_deg)}


PIVOTS = {"crank": (0.0, 0.0), "rocker": (280.0, 0.0), "handle": HAND}  # each turns about it on the frame


def motion(body, theta):
    """The rigid motion (dx, dy, rotation deg about the origin, then the shift) taking a solid of
    ``body`` from its pose at CRANK_DEG to its pose at ``theta``."""
    import build123d

    x0, y0, a0 = poses(CRANK_DEG)[body]
    x1, y1, a1 = poses(theta)[body]
    return build123d.Location((x1, y1, 0), (0, 0, a1)) * build123d.Location((x0, y0, 0), (0, 0, a0)).inverse()


def obb(shape):
    from OCP.Bnd import Bnd_OBB
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_OBB()
    BRepBndLib.AddOBB_s(shape.wrapped, box, True, False, False)
    return box


def moved_obb(box, location):
    """The oriented box moved rigidly (no new fit: its centre and axes turned and shifted)."""
    from OCP.Bnd import Bnd_OBB
    from OCP.gp import gp_Dir, gp_Pnt

    t = location.wrapped.Transformation()
    return Bnd_OBB(gp_Pnt(box.Center()).Transformed(t), *(gp_Dir(d).Transformed(t) for d in (
        box.XDirection(), box.YDirection(), box.ZDirection())), box.XHSize(), box.YHSize(), box.ZHSize())


def round_about_pivot(shape, body) -> bool:
    """A solid whose box at CRANK_DEG is square across the plane and centred on its body's
    pivot: turning it about that pivot leaves it where it was, up to what lies inside its
    outline (a shaft's cross holes)."""
    if body not in PIVOTS:
        return False
    bb = shape.bounding_box()
    cx, cy = 0.5 * (bb.min.X + bb.max.X), 0.5 * (bb.min.Y + bb.max.Y)
    return (abs(cx - PIVOTS[body][0]) < 1e-6 and abs(cy - PIVOTS[body][1]) < 1e-6
            and abs((bb.max.X - bb.min.X) - (bb.max.Y - bb.min.Y)) < 1e-6)


def _overlaps(cad, angles, every_pair):
    """(overlaps found, booleans made): every two solids of different bodies whose oriented
    boxes meet at each angle; unless ``every_pair``, a pair that bears on each other by
    design, or a round part about its pivot against the frame, is made at the first angle
    only (its common volume cannot change as it turns about that axis)."""
    b = cad["build"]
    body = {s.name.replace(" ", "_"): s.body for s in b.solids}
    touching = {frozenset((s.name.replace(" ", "_"), t.replace(" ", "_"))) for s in b.solids for t in s.touches}
    boxes = {n: obb(s) for n, s in cad["solids"].items()}
    still = {n for n, s in cad["solids"].items() if round_about_pivot(s, body[n])}
    found, booleans = [], 0
    for k, theta in enumerate(angles):
        loc = {bd: motion(bd, theta) for bd in set(body.values())}
        placed = {n: moved_obb(boxes[n], loc[body[n]]) for n in boxes}
        names = sorted(placed)
        for i, a in enumerate(names):
            for c in names[i + 1:]:
                if body[a] == body[c] or placed[a].IsOut(placed[c]):
                    continue
                steady = frozenset((a, c)) in touching or (
                    "frame" in (body[a], body[c]) and (a in still or c in still))
                if k and steady and not every_pair:
                    continue
                booleans += 1
                v = common_volume_mm3(loc[body[a]] * cad["solids"][a], loc[body[c]] * cad["solids"][c])
                if v > 1e-6:
                    found.append((theta, a, c, v))
    return found, booleans


def _one_body_overlaps(cad):
    body = {s.name.replace(" ", "_"): s.body for s in cad["build"].solids}
    boxes = {n: obb(s) for n, s in cad["solids"].items()}
    names = sorted(boxes)
    return [(a, c, v) for i, a in enumerate(names) for c in names[i + 1:]
            if body[a] == body[c] and not boxes[a].IsOut(boxes[c])
            and (v := common_volume_mm3(cad["solids"][a], cad["solids"][c])) > 1e-6]


def test_every_pair_of_solids_has_zero_common_volume_at_72_crank_angles(cad):
    found, booleans = _overlaps(cad, np.arange(72) * 5.0, every_pair=False)
    assert booleans >= 40 and found == []
    assert _one_body_overlaps(cad) == []  # the parts of one body, fixed together


@pytest.mark.slow
def test_every_pair_whose_boxes_meet_has_zero_common_volume_at_72_crank_angles(cad):
    found, booleans = _overlaps(cad, np.arange(72) * 5.0, every_pair=True)
    assert booleans > 1000 and found == []


def test_the_solid_check_sees_an_overlap(cad):
    """The same common-volume test on the coupler moved 3 mm toward the rocker's plane is not
    zero against the rocker or the washer between them: the check can fail."""
    import build123d

    coupler = build123d.Pos(0, 0, 3.0) * cad["solids"]["coupler"]
    assert common_volume_mm3(coupler, cad["solids"]["rocker"]) > 0
    assert cad["report"]["solids_collide"] is False and cad["report"]["solid_clearance"]


def test_stl_per_made_part_has_the_parts_size(cad):
    for link, length in (("crank", 144.0), ("coupler", 267.0), ("rocker", 204.0)):
        data = cad["files"][f"stl/{link}.stl"]
        (count,) = struct.unpack("<I", data[80:84])
        assert len(data) == 84 + 50 * count and count > 0
        tri = np.frombuffer(data[84:], dtype=np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")]))
        assert np.ptp(tri["v"].reshape(-1, 3), axis=0) == pytest.approx([length, H, W], abs=1e-3)


BLOCK = ("import sys, importlib.abc\n"
         "class Block(importlib.abc.MetaPathFinder):\n"
         "    def find_spec(self, name, path=None, target=None):\n"
         "        if name.split('.')[0] == 'build123d':\n"
         "            raise ImportError('blocked for the test')\n"
         "sys.meta_path.insert(0, Block())\n"
         "from studies.cli import main\n"
         "sys.exit(main(sys.argv[1:]))\n")


def test_without_build123d_the_command_writes_the_2d_pack(tmp_path):
    out = tmp_path / "pack"
    run = subprocess.run([sys.executable, "-c", BLOCK, "build", "--out", str(out), "--points", "360"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "3D skipped" in run.stdout and "pip install 'ankle-rehab-design[cad]'" in run.stdout
    assert (out / "drawings" / "03-crank.dxf").exists() and not (out / "assembly.step").exists()
