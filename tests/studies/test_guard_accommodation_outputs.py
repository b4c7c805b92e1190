"""The accommodation section of ``ankle-design reproduce``, run in this process on a small
population, and the outputs beside it, checked against a second path.

* The section (``studies.accommodation.section.reproduce_section``) with 200 people and a
  few outer draws: its tables, figures, findings and summary against the people.csv files it
  writes (the share recounted person by person), the crank settings its records hold (their
  swings from the closed-form dead centres of tests/independent.py), a separate run with
  Roaas & Andersson's SDs, and the exact program at the default use fraction 0.8 (the same
  best share as the optimiser's rows).
* The setting a person uses (``check.setting_used``) against the cohort study's rule
  (``studies.patients.device.setting_to_use``), ties of swing included.
* A run keeps no record in memory (a population of 10^6 people does not fit there).

The section's outer draws, curve and people are cut down here (module attributes patched) so
that it runs in a few seconds; its figures are taken where they would be saved.
"""
from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

import independent as ind
from studies import engine
from studies.accommodation import AccommodationConfig, check, figures, optimize, outputs, run, section, settings, study, summary
from studies.accommodation.run import summary_of
from studies.accommodation.uncertainty import UncertaintyConfig
from studies import cli
from studies.cli import main
from studies.config import ReproduceConfig
from studies.paper.context import SectionContext
from studies.patients.device import setting_to_use

PEOPLE, DRAWS = 200, 20
PAPER_MM = (280.0, 104.0, 235.0, 164.0)


class RecordingContext(SectionContext):
    """A section context that also keeps each table's rows and caption as the section gave them."""

    def table(self, name, rows, columns, caption, float_formats=None, **kw):
        self.shared.setdefault("rows", {})[name] = (list(rows), list(columns), caption)
        return super().table(name, rows, columns, caption, float_formats, **kw)


@pytest.fixture
def section_run(tmp_path, monkeypatch):
    """The quick section on 200 people, 20 outer draws and an 11-swing curve; the figures drawn,
    not rendered (with the dpi asked for)."""
    monkeypatch.setattr(section, "SECTION_QUICK_PEOPLE", PEOPLE)
    monkeypatch.setattr(section, "QUICK_UNCERTAINTY", UncertaintyConfig(draws=DRAWS))
    monkeypatch.setattr(section, "QUICK_CURVE_DRAWS", DRAWS)
    monkeypatch.setattr(section, "QUICK_CURVE_DEG", tuple(float(v) for v in range(0, 101, 10)))
    drawn = {}

    def keep(fig, stem, dpi=150):
        drawn[Path(stem).name] = (fig, dpi)
        return [Path(f"{stem}.pdf")]

    monkeypatch.setattr(figures, "save_figure", keep)
    monkeypatch.setattr(outputs, "save_figure", keep)
    ctx = RecordingContext("accommodation", ReproduceConfig(quick=True, dpi=23), tmp_path, {})
    section.reproduce_section(ctx)
    return ctx, drawn


def _people_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _share_pct(rows) -> float:
    return 100.0 * sum(r["fitted"] == "pass" for r in rows) / len(rows)


def _record_settings(run_dir) -> list:
    """The crank settings (mm) the records of a run were checked with."""
    import json

    rec = json.loads(next(Path(run_dir, "records").glob("*.json")).read_text())
    return rec["config"]["settings_mm"]


def _swing_deg(lengths_mm) -> float:
    return math.degrees(ind.rocker_range_rad(*(v / 1000 for v in lengths_mm)))


def test_the_sections_shares_are_the_people_it_wrote_recounted(section_run):
    ctx, _ = section_run
    data = ctx.out_dir / "data" / "accommodation"
    fixed, best = _people_csv(data / "device" / "people.csv"), _people_csv(data / "settings" / "people.csv")
    assert len(fixed) == len(best) == PEOPLE
    assert _record_settings(data / "device") == [list(PAPER_MM)]
    settings_mm = _record_settings(data / "settings")
    assert len(settings_mm) == 3 and all(s[0] == 280.0 and s[2:] == [235.0, 164.0] for s in settings_mm)
    name = f"{_swing_deg(PAPER_MM):.1f}°"
    swings = " / ".join(f"{_swing_deg(s):.1f}" for s in settings_mm)
    rows, columns, caption = ctx.shared["rows"]["accommodation_shares"]
    assert dict(columns)["share"] == "Fitted (%)" and dict(columns)["people"] == "n"
    heads = {r["device"]: r for r in rows if r["device"]}
    assert heads[f"fixed, {name}"]["share"] == pytest.approx(_share_pct(fixed))
    assert heads[f"3 settings, {swings}°"]["share"] == pytest.approx(_share_pct(best))
    assert all(heads[d]["people"] == PEOPLE and heads[d]["group"] == "everyone" for d in heads)
    # each device's group rows follow it and add up to its people
    start = [i for i, r in enumerate(rows) if r["device"]] + [len(rows)]
    for a, b in zip(start[:2], start[1:3]):
        assert sum(r["people"] for r in rows[a + 1:b]) == PEOPLE
        assert [r["group"] for r in rows[a + 1:b]] == ["female 20-44", "female 45-69", "male 20-44", "male 45-69"]
    for r in rows[:start[2]]:  # the left-out parts sum to 100 - fitted
        assert sum(v for k, v in r.items() if k.startswith("out_")) == pytest.approx(100 - r["share"])
    assert f"among {PEOPLE} adults" in caption and "280/104/235/164 mm" in caption and "seed 0" in caption
    tex = (ctx.out_dir / "tables" / "accommodation_shares.tex").read_text()
    assert f"{_share_pct(fixed):.2f}" in tex and f"{_share_pct(best):.2f}" in tex
    assert ctx.summary["people"] == PEOPLE and ctx.summary["seed"] == 0
    assert 100 * ctx.summary["fixed"]["share_fitted"] == pytest.approx(_share_pct(fixed))
    assert 100 * ctx.summary["best3"]["share_fitted"] == pytest.approx(_share_pct(best))
    lo, hi = ctx.summary["best3"]["share_ci95"]
    assert lo < ctx.summary["best3"]["share_fitted"] < hi
    first, second, third = ctx.items
    assert first.startswith(f"The configured device fits {_share_pct(fixed):.1f} % of adults")
    assert second.startswith(f"Three crank holes ({swings}°) fit {_share_pct(best):.1f} %")


def test_the_sd_rows_are_a_run_with_roaas_and_anderssons_sds(section_run):
    ctx, _ = section_run
    rows, _, _ = ctx.shared["rows"]["accommodation_shares"]
    settings_mm = _record_settings(ctx.out_dir / "data" / "accommodation" / "settings")
    want = {}
    for name, mm in (("fixed", [PAPER_MM]), ("3 settings", settings_mm)):
        config = AccommodationConfig(people=PEOPLE, seed=0, rom_sd="roaas_andersson",
                                     settings_mm=tuple(tuple(s) for s in mm))
        records = [{"result": r} for _, r in engine.solve_here("studies.accommodation.study", config)]
        want[name] = summary_of(records, config, UncertaintyConfig(draws=10))["share_fitted"]
    sd_rows = [r for r in rows if "SD 5.8 / 7.5°" in r["device"]]
    assert [r["device"] for r in sd_rows] == ["fixed, SD 5.8 / 7.5°", "3 settings, SD 5.8 / 7.5°"]
    assert [r["share"] for r in sd_rows] == pytest.approx([100 * want["fixed"], 100 * want["3 settings"]])
    assert all(r["inputs"] is None and r["group"] == "everyone" for r in sd_rows)
    sens = ctx.summary["sensitivity_rom_sd"]
    assert sens["rom_sd"] == "roaas_andersson"
    assert sens["fixed"]["share_fitted"] == pytest.approx(want["fixed"])
    assert sens["best3"]["share_fitted"] == pytest.approx(want["3 settings"])
    assert f"sampled at {100 * want['fixed']:.2f} %" in ctx.items[2]


def test_the_tornado_settings_and_use_fraction_tables_hold_the_summarys_numbers(section_run):
    ctx, _ = section_run
    rows, _, caption = ctx.shared["rows"]["accommodation_uncertainty"]
    devices = [r["device"] for r in rows if r["device"]]
    assert len(devices) == 2 and devices[0].startswith("fixed, ") and devices[1].startswith("3 settings, ")
    for part, key in zip(np.split(np.array(rows, dtype=object), [i for i, r in enumerate(rows) if r["device"]][1:]),
                         ("fixed", "best3")):
        u = ctx.summary[key]["uncertainty"]
        assert part[0]["device"].endswith(f"(nominal {100 * u['closed_form_share']:.2f} %)")
        assert [r["input"] for r in part[:-1]] == [t["input"] for t in u["tornado"]]
        for r, t in zip(part[:-1], u["tornado"]):  # each input's two ends, named and in percent
            assert (r["low"], r["high"]) == (t["low"], t["high"])
            assert [r["share_low"], r["share_high"], r["spread"]] == pytest.approx(
                [100 * t["share_low"], 100 * t["share_high"], 100 * t["spread"]])
        last = part[-1]
        assert last["input"] == f"all at once, {DRAWS} draws"
        assert [last["share_low"], last["share_high"]] == pytest.approx([100 * v for v in u["share_ci95"]])
    assert f"{DRAWS} draws (seed 0)" in caption
    settings_rows, _, _ = ctx.shared["rows"]["accommodation_settings"]
    assert [r["k"] for r in settings_rows] == [1, 2, 3]
    assert settings_rows[-1]["share"] == pytest.approx(100 * ctx.summary["best3"]["share_fitted"])
    use_rows, use_columns, _ = ctx.shared["rows"]["accommodation_use_fraction"]
    assert [c for _, c in use_columns[1:]] == [f"Use {u:g}: fitted (%)" for u in (0.7, 0.8, 0.9)]
    assert [r["k"] for r in use_rows] == [1, 2, 3, 4, 5]
    # at the study's own use fraction the exact program over the same candidates gives the optimiser's shares
    assert [r["u1"] for r in use_rows[:3]] == pytest.approx([r["share"] for r in settings_rows])
    assert [t["use_fraction"] for t in ctx.summary["by_use_fraction"]] == [0.7, 0.8, 0.9]


def test_the_sections_figures_show_its_devices(section_run):
    ctx, drawn = section_run
    assert [f["name"] for f in ctx.figures] == ["accommodation_settings_share", "accommodation_share_vs_swing",
                                                "accommodation_left_out"]
    assert {name: dpi for name, (_, dpi) in drawn.items()} == dict.fromkeys(
        ("accommodation_settings_share", "accommodation_share_vs_swing", "accommodation_left_out"), 23)
    data = ctx.out_dir / "data" / "accommodation"
    fixed = _people_csv(data / "device" / "people.csv")
    best = _people_csv(data / "settings" / "people.csv")
    name = f"{_swing_deg(PAPER_MM):.1f}°"
    ax_all = drawn["accommodation_share_vs_swing"][0].axes[0]
    mark = next(ln for ln in ax_all.get_lines() if ln.get_label().startswith(f"configured {name}: "))
    assert mark.get_xdata()[0] == pytest.approx(_swing_deg(PAPER_MM), abs=1e-6)
    assert mark.get_ydata()[0] == pytest.approx(_share_pct(fixed))
    assert list(ax_all.get_lines()[0].get_xdata()) == [float(v) for v in range(0, 101, 10)]
    planes = drawn["accommodation_left_out"][0].axes
    left = [sum(r["fitted"] == "fail" for r in rows) for rows in (fixed, best)]
    assert planes[0].get_title() == f"fixed {name}, everyone: {left[0]} of {PEOPLE} left out"
    assert planes[5].get_title() == f"3 settings, everyone: {left[1]} of {PEOPLE} left out"
    k_axis = drawn["accommodation_settings_share"][0].axes[0]
    assert list(k_axis.get_xticks()) == [1, 2, 3]
    captions = {f["name"]: f["caption"] for f in ctx.figures}
    # each caption names what its figure draws: the axes and the legend's entries
    assert k_axis.get_xlabel() == "crank settings k" and k_axis.get_ylabel() == "people fitted (%)"
    assert captions["accommodation_settings_share"].startswith(
        "The best share fitted against the number of crank settings, with its 95 % interval and the upper bound")
    assert sorted(t.get_text() for t in k_axis.get_legend().get_texts()) == ["best share (95 % CI)", "upper bound"]
    assert f"the configured device ({name})" in captions["accommodation_share_vs_swing"]
    assert f"Who the configured device ({name}, top)" in captions["accommodation_left_out"]


# --- the command's options at their edges --------------------------------------------------------------

SMALL = ["--people", "30", "--block-size", "30", "--uncertainty-draws", "10", "--no-figures", "--no-progress"]


@pytest.mark.parametrize("argv, option", [(["--jobs", "0"], "--jobs"), (["--jobs", "257"], "--jobs"),
                                          (["--min-hole-spacing-mm", "-0.5"], "--min-hole-spacing-mm")])
def test_an_option_past_its_edge_is_refused_naming_it(tmp_path, capsys, argv, option):
    out = tmp_path / "out"
    assert main(["accommodation", *SMALL, *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{option} = {argv[1]}" in err, err
    assert not out.exists()


def test_an_out_that_is_a_file_is_refused_naming_out(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("a file\n")
    assert main(["accommodation", *SMALL, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err, err
    assert out.read_text() == "a file\n"


@pytest.mark.parametrize("argv", [["--jobs", "1"], ["--jobs", "256"], ["--min-hole-spacing-mm", "0"]])
def test_an_option_at_its_edge_is_taken(tmp_path, argv):
    """--jobs 1..256; a hole spacing of 0 mm (no minimum) is valid; the run writes its summary."""
    out = tmp_path / "out"
    if argv[0] == "--jobs" and argv[1] == "256":  # taken, but not started: 256 processes for 30 people
        from studies.accommodation import cli as acc_cli

        args = cli.build_parser("accommodation").parse_args(["accommodation", *SMALL, *argv, "--out", str(out)])
        assert acc_cli.prepare(args)[0].jobs == 256
        return
    assert main(["accommodation", *SMALL, *argv, "--out", str(out)]) == 0
    assert (out / "accommodation.json").exists()


# --- the candidates' intervals, histogrammed ---------------------------------------------------------

def test_the_interval_histograms_by_hand():
    """Six people's candidate intervals [lo, hi] over m = 6 candidates: the exact histogram
    counts the non-empty ones; the widened one (the upper bound's) starts each a step lower,
    down to 0, and keeps an empty interval one step short ([lo - 1, lo - 1]); a person no
    candidate passes the use criterion for (lo = m) is in neither."""
    lo = [2, 0, 3, 5, 6, 1]
    hi = [4, 3, 2, 3, 5, 1]
    records = [{"result": {"lo": lo[:4], "hi": hi[:4], "rom_deg": [60.0, 40.0, 75.0, 90.0]}},
               {"result": {"lo": lo[4:], "hi": hi[4:], "rom_deg": [100.0, 50.0]}}]
    swings = [30.0, 40.0, 50.0, 60.0, 70.0, 80.0]
    exact, widened, n, other = study.interval_histograms(iter(records), 6, swings, (0.5,))
    assert n == 6

    def hist(cells):
        h = np.zeros((6, 6), dtype=np.int64)
        for a, b in cells:
            h[a, b] += 1
        return h

    assert np.array_equal(exact, hist([(2, 4), (0, 3), (1, 1)]))
    assert np.array_equal(widened, hist([(1, 4), (0, 3), (2, 2), (0, 1)]))
    # at use 0.5 the first candidate of swing >= 0.5 (P + D): 30, 30, 40, 50, 50, 30 deg -> 0, 0, 1, 2, 2, 0
    assert list(other) == [0.5]
    assert np.array_equal(other[0.5], hist([(0, 4), (0, 3), (1, 2), (2, 3), (2, 5), (0, 1)]))


def test_the_optimiser_keeps_the_end_margin_as_the_device_check_does(tmp_path):
    """With a 4 deg end margin the best 1 and 2 settings are the brute-force best over the
    candidates each checked on its own with that margin, and the chosen device's own check fits
    as many (the candidates' intervals must carry the margin, not only the device run)."""
    margin = 4.0
    config = AccommodationConfig(people=200, seed=6, check_points=360, end_margin_deg=margin)
    opt = optimize(config, 2, 2.0, tmp_path, min_spacing_mm=0.0)  # no hole spacing: every pair a candidate
    table = settings.candidate_table((280.0, 235.0, 164.0), 2.0)
    people = config.draw(opt["device_run"].cases[0])
    force, arm = check.person_loads(people, config.load_model)

    def members(end_margin):
        return np.array([check.check_setting(check.setting_response(table.lengths(j), points=360), people, force,
                                             arm, "window_centre", 0.8, end_margin)["overall"]
                         for j in range(len(table))])

    fits = members(margin)
    assert (members(0.0) & ~fits).any()  # the margin binds on these people
    for row in opt["rows"]:
        best = max(int(fits[list(c)].any(axis=0).sum()) for c in itertools.combinations(range(len(table)), row["k"]))
        assert row["fitted"] == best, row["k"]
    assert summary(opt["device_run"])["fitted"] == opt["rows"][-1]["fitted"]


# --- the setting a person uses --------------------------------------------------------------------------

@pytest.mark.parametrize("swings", [(50.0, 50.0, 40.0, 40.0), (40.0, 55.0, 55.0), (62.0, 48.0, 55.0, 48.0, 62.0, 70.0)])
def test_the_setting_used_is_the_cohort_studys_choice_ties_included(swings):
    """Of the passing settings the largest swing, and of equal swings the last hole, as
    studies.patients.device.setting_to_use picks it (max of (swing, index))."""
    rng = np.random.default_rng(len(swings))
    overall = rng.random((len(swings), 400)) < 0.6
    overall[:, 0] = True  # every setting passes: the tie at the largest swing decides
    used = check.setting_used(overall, swings)
    for i in range(overall.shape[1]):
        want = setting_to_use([(s, {"overall": "pass" if overall[k, i] else "fail"}) for k, s in enumerate(swings)])
        assert used[i] == (-1 if want is None else want)


def test_a_run_keeps_no_record_in_memory(tmp_path):
    acc = run(AccommodationConfig(people=40, block_size=15, check_points=360), tmp_path)
    assert len(acc.cases) == 3 and not any(acc.outcome.records)
    assert sum(len(r["result"]["columns"]["sex"]) for r in acc.records()) == 40  # read back from disk
