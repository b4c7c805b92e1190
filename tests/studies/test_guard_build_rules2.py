"""`build --from-json` with an `accommodation --json` result, in-process and without running the
study: the result's device (device.settings[].lengths_mm, one crank hole per setting, each
named by its swing) and, with --settings-count K, its optimiser's K-setting device
(optimized.common_mm, rows[].cranks_mm, verified_settings), in the format
tests/studies/test_build_json.py reads from the real command. The lengths are built rounded
to 0.1 mm (docs/BUILD.md); a K the optimiser has no device for, or one it did not verify, is
refused naming it."""
from __future__ import annotations

import json

import pytest

from studies.validate import UsageError


def prepared(tmp_path, result, *extra):
    """(config, build) as `build --from-json FILE ...` prepares them."""
    from studies.build.cli import prepare
    from studies.cli import build_parser

    source = tmp_path / "accommodation.json"
    source.write_text(json.dumps(result))
    argv = ["build", "--from-json", str(source), "--out", str(tmp_path / "pack"), "--no-cad", "--points", "360",
            "--tube", "10", "20", "1.5", *extra]
    args = build_parser("build").parse_args(argv)
    args._argv = argv
    return prepare(args)


def result(verified=(True, True)):
    settings = [{"lengths_mm": [280.0, c, 235.0, 164.0], "swing_deg": s} for c, s in ((92.0, 55.0), (104.0, 62.0))]
    rows = [{"k": 1, "cranks_mm": [98.04], "swings_deg": [58.0]},
            {"k": 2, "cranks_mm": [86.96, 104.04], "swings_deg": [52.0, 62.0]}]
    return {"people": 400, "device": {"settings": settings},
            "optimized": {"common_mm": [280.02, 234.97, 164.04], "rows": rows, "verified_settings": list(verified)}}


def test_the_accommodation_device_gets_one_crank_hole_per_setting(tmp_path):
    config, b = prepared(tmp_path, result())
    assert b.sizes.tubes["crank"].holes == pytest.approx((0.0, 92.0, 104.0), abs=1e-9)
    assert b.labels == ("55 deg", "62 deg")
    assert config.source == "accommodation device accommodation.json"


def test_the_optimisers_k_setting_device_is_built_rounded(tmp_path):
    config, b = prepared(tmp_path, result(), "--settings-count", "2")
    assert [r[1] for r in b.lengths] == pytest.approx([87.0, 104.0], abs=1e-9)
    assert [b.lengths[0][k] for k in (0, 2, 3)] == pytest.approx([280.0, 235.0, 164.0], abs=1e-9)
    assert config.crank_mm == (86.96, 104.04) and b.labels == ("52 deg", "62 deg")


@pytest.mark.parametrize("count, verified, needle", [
    ("3", (True, True), "--settings-count = 3: the result's optimiser has devices of [1, 2] settings"),
    ("2", (True, False), "optimized.verified_settings[1] = False: that device is not verified"),
])
def test_a_k_without_a_verified_device_is_refused_naming_it(tmp_path, count, verified, needle):
    with pytest.raises(UsageError) as err:
        prepared(tmp_path, result(verified), "--settings-count", count)
    assert needle in str(err.value)
    assert not (tmp_path / "pack").exists()
