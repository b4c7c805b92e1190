"""`build --from-json` takes every device the tool designs: an `optimize --json` result, a
cohort device (`patients --settings-deg ... --out DIR`) and an `accommodation --json` result
(its device, or with --settings-count K its optimiser's K-setting device), each made here by
the real command or in its documented format, and builds it rounded to 0.1 mm with one crank
hole per setting; what cannot be built is refused naming the field. The accommodation device
goes through the whole command and its pack; the others through the command's ``prepare``
(every check and the build, all but writing the files the other tests read back)."""
import contextlib
import io
import json

import ezdxf
import pytest

from studies.cli import main


def run(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def build_pack(tmp_path, source, *extra):
    pack = tmp_path / "pack"
    code, out, err = run("build", "--from-json", str(source), "--out", str(pack), "--no-cad", "--points", "360",
                         *extra)
    summary = json.loads((pack / "summary.json").read_text()) if code == 0 else None
    return code, summary, err, pack


def prepared(source, *extra):
    """(config, build) from `build --from-json SOURCE ...` as the command prepares it."""
    from studies.build.cli import prepare
    from studies.cli import build_parser

    argv = ["build", "--from-json", str(source), "--out", str(source.parent / "unused"), "--no-cad", "--points",
            "360", *extra]
    args = build_parser("build").parse_args(argv)
    args._argv = argv
    return prepare(args)


def crank_pivots(pack, summary):
    block = ezdxf.readfile(pack / summary["drawings"]["crank"]["file"]).blocks.get("VIEW_1")
    return sorted(round(c.dxf.center.x, 6) for c in block.query("CIRCLE") if c.dxf.layer == "HOLES")


@pytest.fixture(scope="module")
def accommodation(tmp_path_factory):
    out = tmp_path_factory.mktemp("acc")
    # candidate swings 2 deg apart (the default's 0.1 deg gives 20 times the candidates) and
    # no figures: what the build reads is the device and its K-setting rows, whatever they are
    code, printed, err = run("accommodation", "--optimize-settings", "3", "--people", "400", "--out",
                             str(out / "run"), "--json", "--candidate-step-deg", "2", "--no-figures",
                             "--jobs", "1", "--no-progress")
    assert code == 0, err
    path = out / "accommodation.json"
    path.write_text(printed)
    return path, json.loads(printed)


def test_an_optimize_result_is_built_rounded(tmp_path):
    code, printed, err = run("optimize", "--json", "--starts", "2")
    assert code == 0, err
    result = json.loads(printed)
    source = tmp_path / "opt.json"
    source.write_text(printed)
    config, b = prepared(source)
    want = tuple(round(v, 1) for v in result["lengths_mm"])
    assert b.lengths[0] == pytest.approx(want, abs=1e-9)
    assert config.lengths_mm(0) == pytest.approx(result["lengths_mm"], abs=1e-12)
    assert b.sizes.tubes["crank"].holes == pytest.approx((0.0, want[1]), abs=1e-9)
    assert config.source == "optimize result opt.json"


def test_the_accommodation_device_has_one_crank_hole_per_setting(tmp_path, accommodation):
    path, result = accommodation
    code, summary, err, pack = build_pack(tmp_path, path)
    assert code == 0, err
    cranks = [round(s["lengths_mm"][1], 1) for s in result["device"]["settings"]]
    assert summary["lengths_mm"]["crank"] == pytest.approx(cranks, abs=1e-9)
    assert crank_pivots(pack, summary)[1:] == pytest.approx(sorted(cranks), abs=1e-9)
    assert summary["settings"] == [f"{s['swing_deg']:g} deg" for s in result["device"]["settings"]]
    assert len(summary["tolerance_budget"]) == len(cranks)


def test_an_accommodation_optimisers_k_setting_device(tmp_path, accommodation):
    path, result = accommodation
    row = next(r for r in result["optimized"]["rows"] if r["k"] == 2)
    _, b = prepared(path, "--settings-count", "2")
    assert [r[1] for r in b.lengths] == pytest.approx([round(v, 1) for v in row["cranks_mm"]], abs=1e-9)
    common = [round(v, 1) for v in result["optimized"]["common_mm"]]
    assert [b.lengths[0][k] for k in (0, 2, 3)] == pytest.approx(common)
    code, _, err, pack = build_pack(tmp_path / "four", path, "--settings-count", "4")
    assert code == 2 and err.count("\n") == 1 and "--settings-count = 4" in err and "[1, 2, 3]" in err
    assert not pack.exists()


def test_crank_holes_closer_than_the_minimum_are_refused(tmp_path):
    """The issue's 5-setting accommodation device put two crank holes 11.26 mm apart, under
    build's 12 mm: an accommodation result in that format is refused, naming the holes."""
    settings = [{"lengths_mm": [280.0, c, 235.0, 164.0], "swing_deg": s} for c, s in ((80.0, 55.0), (91.26, 64.0))]
    source = tmp_path / "acc.json"
    source.write_text(json.dumps({"people": 10, "device": {"settings": settings}}))
    code, _, err, pack = build_pack(tmp_path, source)
    assert code == 2 and err.count("\n") == 1 and "80 and 91.3 mm are 11.30 mm apart" in err
    assert "least spacing 12 mm" in err and not pack.exists()


def test_a_cohort_device_is_built_and_an_unverified_one_refused(tmp_path):
    device = {"success": True, "common_mm": {"ground": 294.39, "coupler": 300.0, "rocker": 127.59},
              "settings": [{"target_range_deg": 60.0, "crank_mm": 61.99}, {"target_range_deg": 80.0,
                                                                          "crank_mm": 79.96}],
              "worst_case": {"load": {"force_n": 71.78, "direction_deg": -90.0, "arm_m": 0.12759}}}
    source = tmp_path / "cohort_device.json"
    source.write_text(json.dumps(device))
    config, b = prepared(source)
    assert b.sizes.tubes["crank"].holes == pytest.approx((0.0, 62.0, 80.0), abs=1e-9)
    assert (config.load_n, config.load_arm_mm, config.load_direction_deg) == pytest.approx((71.78, 127.59, -90.0))
    assert b.labels == ("60 deg", "80 deg")
    source.write_text(json.dumps({**device, "success": False}))
    code, _, err, _ = build_pack(tmp_path / "second", source)
    assert code == 2 and "not verified for every setting" in err


@pytest.mark.parametrize("body, needle", [
    ({"device": {"settings": []}, "people": 3}, "device.settings = []"),
    ({"device": {"settings": [{"lengths_mm": [280, 90, 235]}]}, "people": 3}, "device.settings[0].lengths_mm"),
    ({"device": {"settings": [{"lengths_mm": [280, 90, 235, 164]}, {"lengths_mm": [281, 99, 235, 164]}]},
      "people": 3}, "ground, coupler and rocker differ"),
    ({"common_mm": {"ground": 280}, "settings": []}, "common_mm"),
    ({"x": 1}, "not an `optimize --json` result"),
])
def test_bad_device_files_are_one_line_errors(tmp_path, body, needle):
    source = tmp_path / "bad.json"
    source.write_text(json.dumps(body))
    code, _, err, pack = build_pack(tmp_path, source)
    assert code == 2 and err.count("\n") == 1 and needle in err and "--from-json" in err, err
    assert not pack.exists()
