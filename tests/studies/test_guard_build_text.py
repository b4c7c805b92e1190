"""What a workshop reads in the build pack, checked in-process on a small build (the paper's
device, the stress sizing's 10 x 20 x 1.5 tube, 360 crank angles, no 3D part): the bill of
materials' descriptions, a drawing's overall sizes read back from its DXF, the utilisation
table's units, the first-angle projection symbol of every title block (ISO 128-30), the
report's table of made parts, the foot plate's screws where the shaft at O4 binds, the
command's documented defaults, the link-length limit each side of its edge, a pack written
over an earlier one.

Each test builds its own device (no module fixture): mutmut charges a function to the tests
that call it, and a module fixture's calls only to the first test that uses it."""
from __future__ import annotations

import io

import ezdxf
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from formulation.design import MAX_LINK_LENGTH_M
from studies.build import BuildConfig, build

TUBE = (10.0, 20.0, 1.5)  # the lightest catalogue tube passing the paper load (solvers.tube_sizing)
CRANK_MM = 104.0  # the paper's crank (Table 2)
BORE_6000_MM = 10.0  # ISO 15: a 6000 bearing is 10 x 26 x 8; its shaft is the bore
M5_CLEARANCE_MM = 5.5  # ISO 273 medium
FOOT_SCREW_SPACING_MM = 60.0  # docs/BUILD.md: the load's point +- 30 mm


def small_build(**kw):
    return build(BuildConfig(tube_mm=TUBE, clearance_points=360, **kw))


def test_every_bought_part_is_described_by_its_standard_designation():
    """A bought row of the BOM orders the part by its designation: its description is that
    designation (the clevis pins ISO 2341 B 6 mm, the bushes ISO 3547 6 x 8 x 10, the 6000
    bearings), never empty; the chain's is its ISO 606 roller chain."""
    from studies.build.bom import bom_rows

    rows = [r for r in bom_rows(small_build()) if not r["drawing"]]
    assert len(rows) >= 15
    for r in rows:
        if r["part"] == "chain":
            assert r["description"].startswith("roller chain ISO 606 08A-1")
        else:
            assert r["description"] == r["part"] and r["description"], r
    parts = [r["description"] for r in rows]
    assert any(p.startswith("ISO 2341 - B - 6 x") for p in parts)
    assert "ISO 3547 - 6 x 8 x 10 - CuSn8P" in parts
    assert "ball bearing 6000-2RS" in parts


def test_a_shafts_end_view_is_as_big_as_the_shaft_in_its_dxf():
    """The O2 shaft's drawing: its end view is one circle, the 6000 bearing's 10 mm bore, and
    the DXF's overall dimensions of that view read 10 x 10; the side view's the shaft's length
    by 10."""
    from studies.build.drawings import part_drawing
    from studies.build.dxf_parts import part_dxf_text

    b = small_build()
    d = part_drawing(b, "shaft O2")
    end = next(v for v in d.views if v.name.startswith("end"))
    assert [r for *_, r in end.circles] == [0.5 * BORE_6000_MM]
    assert d.size[end.name] == pytest.approx((-5.0, -5.0, 5.0, 5.0))
    msp = ezdxf.read(io.StringIO(part_dxf_text(b, d, []))).modelspace()
    measured = sorted(round(dim.get_measurement(), 6) for dim in msp.query("DIMENSION"))
    side = d.size[d.views[0].name]
    length = side[2] - side[0]
    assert measured == pytest.approx(sorted([length, BORE_6000_MM, BORE_6000_MM, BORE_6000_MM]))


def test_the_utilisation_table_gives_the_beam_stress_in_mpa():
    """The link tubes' beam-stress row: the stress sizing's largest stress against the
    aluminium's strength over the safety factor, in MPa, as every other stress row."""
    b = small_build()
    row = next(r for r in b.checks if r["part"] == "link tubes")
    assert row["check"] == "beam stress" and row["unit"] == "MPa"
    assert row["value"] == pytest.approx(b.stress["max_stress_mpa"], rel=1e-12)
    assert row["allowable"] == pytest.approx(276.0 / 1.5, rel=1e-12)  # 6061-T6's yield, EN 755-2
    assert {r["unit"] for r in b.checks if "stress" in r["check"] or "bending" in r["check"]} == {"MPa"}


def test_every_title_block_carries_the_first_angle_symbol():
    """ISO 128-30's first-angle symbol: the truncated cone seen from the side (a trapezoid,
    its big end on the left) and, to its right and clear of it, its end view: two concentric
    circles whose diameters are the cone's two end heights."""
    from studies.build.drawings import REVISION
    from studies.build.sheets import title_block

    fig = Figure()
    title_block(fig, [("part", "crank")], "Ankle device, crank", "AD-ABCDEF-03", "sheet 6/18")
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert "Ankle device, crank" in texts and f"AD-ABCDEF-03  rev {REVISION}   sheet 6/18" in texts
    polys = [p.get_xy() for p in ax.patches if isinstance(p, Polygon)]
    cone = next(p for p in polys if len(p) <= 5)
    rings = [p for p in polys if len(p) > 5]
    assert len(rings) == 2
    left, right = cone[:, 0].min(), cone[:, 0].max()
    at_left = cone[abs(cone[:, 0] - left) < 1e-12, 1]
    at_right = cone[abs(cone[:, 0] - right) < 1e-12, 1]
    big, small = at_left.max() - at_left.min(), at_right.max() - at_right.min()
    assert small == pytest.approx(0.5 * big)
    assert all(r[:, 0].min() > right for r in rings)  # beside the side view, not over it
    heights = sorted(r[:, 1].max() - r[:, 1].min() for r in rings)
    assert heights == pytest.approx([small, big], rel=1e-3)
    centres = [(0.5 * (r[:, 0].min() + r[:, 0].max()), 0.5 * (r[:, 1].min() + r[:, 1].max())) for r in rings]
    assert centres[0] == pytest.approx(centres[1], abs=1e-3 * big)  # concentric (to the polygons' facets)


def test_the_reports_table_lists_each_made_part_on_its_sheet():
    """The report's build table: each made part once, on sheets 01.. in drawing order (the
    frame plate first), the crank cut to its pivot span plus two end margins of
    max(2 D, h / 2) = 20 mm (docs/BUILD.md: D = 10 the shaft's hole, h = 20)."""
    from studies.build.section import summary_rows

    rows = summary_rows(small_build())
    assert [r["drawing"] for r in rows] == [f"{k:02d}" for k in range(1, len(rows) + 1)]
    assert rows[0]["part"] == "frame plate"
    crank = next(r for r in rows if r["part"] == "crank")
    assert crank["qty"] == 1 and crank["cut"] == pytest.approx(CRANK_MM + 2 * max(2 * 10.0, TUBE[1] / 2))
    assert crank["stock"] == "10 x 20 x 1.5"


def test_the_foot_plate_screws_keep_clear_of_the_o4_shaft_when_the_load_is_near_it():
    """With the load 30 mm from O4 its point +- 30 mm would put a screw on the shaft: the pair
    moves out along the rocker until the first M5 clearance hole keeps 2 mm of material to
    the 10 mm shaft (its position to 0.1 mm), the two still 60 mm apart."""
    b = small_build(load_arm_mm=30.0)
    foot = next(s for s in b.solids if s.name == "foot plate")
    xs = sorted(c.centre[0] for c in foot.cuts if c.radius == pytest.approx(0.5 * M5_CLEARANCE_MM))
    assert len(xs) == 2 and xs[1] - xs[0] == pytest.approx(FOOT_SCREW_SPACING_MM, abs=1e-9)
    material = xs[0] - 0.5 * M5_CLEARANCE_MM - 0.5 * BORE_6000_MM
    assert 2.0 - 1e-9 <= material <= 2.1 + 1e-9


def test_the_commands_defaults_are_the_documented_ones(tmp_path):
    """`build` with no device option: the paper's lengths, the handle's shaft 300 mm straight
    up from O2 (docs/BUILD.md: --chain-centre-mm default 300), the paper's load."""
    from formulation.design import ExternalLoad
    from studies.build.cli import prepare
    from studies.cli import build_parser

    argv = ["build", "--out", str(tmp_path / "pack"), "--no-cad", "--points", "360", "--tube", *map(str, TUBE)]
    args = build_parser("build").parse_args(argv)
    args._argv = argv
    config, b = prepare(args)
    assert config.lengths_mm(0) == (280.0, CRANK_MM, 235.0, 164.0)
    assert config.chain_centre_mm == 300.0 and b.sizes.drive.hand == pytest.approx((0.0, 300.0), abs=1e-9)
    load = ExternalLoad()
    assert (config.load_n, config.load_arm_mm, config.load_direction_deg) == pytest.approx(
        (load.force_n, 1000.0 * load.arm_m, load.direction_deg))


@pytest.mark.parametrize("ground_mm, ok", [(1000.0 * MAX_LINK_LENGTH_M, True), (1000.0 * MAX_LINK_LENGTH_M + 0.5, False)])
def test_a_link_is_at_most_the_models_longest(ground_mm, ok):
    """formulation.design's longest link (2 m) is the build's too: accepted at it, refused
    0.5 mm over it with the field, its value and the range."""
    if ok:
        assert BuildConfig(ground_mm=ground_mm).ground_mm == ground_mm
    else:
        top = f"{1000.0 * MAX_LINK_LENGTH_M:g}"
        with pytest.raises(ValueError, match=rf"BuildConfig.ground_mm = {ground_mm!r}: .*\(0, {top}\] mm"):
            BuildConfig(ground_mm=ground_mm)


def test_a_pack_written_over_an_earlier_one_replaces_it_whole(tmp_path):
    """The second pack's files only, no staging or replaced directory left beside it."""
    from studies.build.outputs import write_pack

    out = tmp_path / "pack"
    write_pack({"summary.json": b"1", "drawings/a.dxf": b"a"}, out)
    write_pack({"summary.json": b"2", "bom.csv": b"b"}, out)
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == ["bom.csv", "summary.json"]
    assert (out / "summary.json").read_bytes() == b"2"
    assert [p.name for p in tmp_path.iterdir()] == ["pack"]

