"""The accommodation study's figures read back from their matplotlib artists: what a reader
sees (each line's points, each band's edges, the colours, the legend's and titles' words and
counts), checked against the inputs given and against a second path.

* The share against the swing (``plot_share_vs_swing``) on a curve and a device typed here:
  every number drawn is 100 x the fraction given, at the swing given.
* The boundaries on the plane of the ankle limits (``_boundaries``) against the fit rule
  written out: window-centred, a setting of swing s fits when s + 2 m <= P + D (the range
  boundary) and s >= u (P + D) (the use boundary, P + D = s / u); neutral, when P and D are
  each at least s / 2 + m.
* The planes of a run (``plot_ankle_planes``): each panel's people, classes and counts against
  the rows of people.csv (``studies.accommodation.run.people_rows``) for the same records.

The figure is taken where it would be saved (``save_figure`` replaced), so nothing is
rendered; the fixtures are per test, as mutmut's stats need (docs/MUTATION.md).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgba

from studies import engine
from studies.accommodation import AccommodationConfig, figures
from studies.accommodation.run import people_rows, setting_swings_deg
from studies.reporting.figures import new_figure

PAPER_MM = (280.0, 104.0, 235.0, 164.0)
SHORT_MM = (280.0, 90.0, 235.0, 164.0)


@pytest.fixture
def drawn(monkeypatch):
    """The figures the study would save, with the dpi asked for, instead of the files."""
    figs = []

    def keep(fig, stem, dpi=150):
        figs.append((fig, dpi))
        return []

    monkeypatch.setattr(figures, "save_figure", keep)
    return figs


def _line(ax, label):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, f"{label!r} among {[ln.get_label() for ln in ax.get_lines()]}"
    return found[0]


def _legend_texts(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _band(collection) -> np.ndarray:
    """The (x, y) vertices of a filled band."""
    return np.vstack([p.vertices for p in collection.get_paths()])


def _bands(ax) -> list:
    return [c for c in ax.collections if isinstance(c, PolyCollection)]


def _segments(ax) -> list:
    return [(c, s) for c in ax.collections if isinstance(c, LineCollection) for s in c.get_segments()]


# --- the share against the swing ----------------------------------------------------------------------

SWINGS = [20.0, 40.0, 60.0]
CURVE = {"swings_deg": np.array(SWINGS),
         "everyone": {"nominal": np.array([0.10, 0.50, 0.90]),
                      "ci95": np.array([[0.05, 0.40, 0.85], [0.15, 0.60, 0.95]])},
         "groups": {("female", "20-44"): {"nominal": np.array([0.2, 0.3, 0.4]),
                                          "ci95": np.array([[0.1, 0.2, 0.3], [0.3, 0.4, 0.5]])},
                    ("male", "45-69"): {"nominal": np.array([0.6, 0.7, 0.8]),
                                        "ci95": np.array([[0.5, 0.6, 0.7], [0.65, 0.75, 0.85]])}}}
DEVICE = {"share_fitted": 0.1234, "share_ci95": [0.10, 0.15], "uncertainty": {"share_ci95": [0.08, 0.19]}}


def _vertices_at(band, x):
    """The band's y values at the swing ``x`` (its lower and upper edge)."""
    v = _band(band)
    return sorted(set(np.round(v[np.isclose(v[:, 0], x), 1], 9)))


def test_the_share_curve_is_drawn_in_percent_with_its_band(drawn):
    figures.plot_share_vs_swing(CURVE, [("configured 54.5°", 54.5, DEVICE)], "unused", dpi=37)
    (fig, dpi), = drawn
    assert dpi == 37
    ax_all, ax_groups = fig.axes
    line = _line(ax_all, "closed form, nominal inputs")
    assert line.get_xdata().tolist() == SWINGS
    assert np.allclose(line.get_ydata(), [10.0, 50.0, 90.0])
    assert to_rgba(line.get_color()) == to_rgba("black") and line.get_linestyle() == "-"
    band, = _bands(ax_all)
    assert band.get_label() == "95 % over the inputs"
    assert tuple(band.get_facecolor()[0]) == to_rgba("0.8")
    for x, lo, hi in zip(SWINGS, [5.0, 40.0, 85.0], [15.0, 60.0, 95.0]):
        assert _vertices_at(band, x) == pytest.approx([lo, hi])
    for ax in (ax_all, ax_groups):
        assert ax.get_xlim() == (20.0, 60.0) and ax.get_ylim() == (0.0, 100.0)
        assert ax.get_xlabel() == "swing of a one-setting device (°)"
    assert ax_all.get_ylabel() == "people fitted (%)"
    assert ax_all.get_title() == "everyone"
    assert ax_groups.get_title() == "per sex and age band (bands: 95 % over the inputs)"


def test_a_device_is_marked_with_its_share_and_both_intervals_in_red(drawn):
    figures.plot_share_vs_swing(CURVE, [("configured 54.5°", 54.5, DEVICE)], "unused")
    ax_all = drawn[0][0].axes[0]
    label = "configured 54.5°: 12.3 % (8.0-19.0 %)"  # the sampled share, then the inputs' interval
    mark = _line(ax_all, label)
    assert mark.get_xdata().tolist() == [54.5] and mark.get_ydata() == pytest.approx([12.34])
    assert mark.get_marker() == "o" and to_rgba(mark.get_color()) == to_rgba("tab:red")
    assert label in _legend_texts(ax_all) and "95 % over the inputs" in _legend_texts(ax_all)
    by_width = {}
    for coll, seg in _segments(ax_all):
        assert tuple(coll.get_color()[0]) == to_rgba("tab:red")
        by_width[float(coll.get_linewidth()[0])] = seg
    # thin: the interval over the model's inputs; thick: the sampling interval
    assert by_width[0.8] == pytest.approx(np.array([[54.5, 8.0], [54.5, 19.0]]))
    assert by_width[3.0] == pytest.approx(np.array([[54.5, 10.0], [54.5, 15.0]]))
    caps = [ln for ln in ax_all.get_lines() if ln.get_marker() == "_"]
    assert len(caps) == 1 and caps[0].get_ydata() == pytest.approx([8.0, 19.0])


def test_each_group_is_drawn_in_its_colour_and_a_missing_group_is_left_out(drawn):
    figures.plot_share_vs_swing(CURVE, [], "unused")
    ax_groups = drawn[0][0].axes[1]
    assert _legend_texts(ax_groups) == ["female 20-44", "male 45-69"]
    bands = _bands(ax_groups)
    assert len(bands) == 2
    for (key, colour), band in zip([(("female", "20-44"), "tab:red"), (("male", "45-69"), "tab:purple")], bands):
        line = _line(ax_groups, f"{key[0]} {key[1]}")
        assert to_rgba(line.get_color()) == to_rgba(colour)
        assert np.allclose(line.get_ydata(), 100 * CURVE["groups"][key]["nominal"])
        assert tuple(band.get_facecolor()[0]) == pytest.approx(to_rgba(colour, 0.2))
        lo, hi = 100 * CURVE["groups"][key]["ci95"]
        for x, a, b in zip(SWINGS, lo, hi):
            assert _vertices_at(band, x) == pytest.approx([a, b])


def test_both_legends_stay_in_the_upper_left_corner_whatever_the_curve(drawn):
    """A falling curve crowds the upper left, where a legend placed "best" would move away from;
    the study's legends stay there in both panels, as every figure of the study has them."""
    falling = {**CURVE, "everyone": {"nominal": np.array([0.90, 0.50, 0.10]),
                                     "ci95": np.array([[0.85, 0.40, 0.05], [0.95, 0.60, 0.15]])}}
    figures.plot_share_vs_swing(falling, [("configured 54.5°", 54.5, DEVICE)], "unused")
    fig = drawn[0][0]
    fig.canvas.draw()
    for ax in fig.axes:
        box, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
        assert box.x0 - frame.x0 < 0.1 * frame.width and frame.y1 - box.y1 < 0.1 * frame.height


# --- the boundaries on the plane of the ankle limits --------------------------------------------------

def _axes():
    return new_figure(4.0, 3.0).subplots()


def _shaded(band, p, d) -> np.ndarray:
    """Whether each point (p, d) lies in the shaded band."""
    pts = np.column_stack([p, d])
    return np.any([np.zeros(len(p), dtype=bool)] + [path.contains_points(pts) for path in band.get_paths()], axis=0)


def _grid(p_max, top, away_from):
    """Points of the plot at least 0.3 deg from every line of ``away_from`` ((a, b, c): a P + b D = c)."""
    p, d = (v.ravel() for v in np.meshgrid(np.arange(0.25, p_max, 0.5), np.arange(0.25, top, 0.5)))
    keep = np.ones(len(p), dtype=bool)
    for a, b, c in away_from:
        keep &= np.abs(a * p + b * d - c) / math.hypot(a, b) > 0.3
    return p[keep], d[keep]


def test_window_centred_the_band_is_where_the_setting_fits_between_its_range_and_use_boundaries():
    ax = _axes()
    s, u, m, top, p_max = 50.0, 0.8, 2.0, 45.0, 80.0
    figures._boundaries(ax, [s], "window_centre", u, m, [1.0, p_max], top, label=True)
    solid, dashed = ax.get_lines()
    assert solid.get_label() == "50.0°: range (solid), use (dashed)"
    for line in (solid, dashed):
        assert to_rgba(line.get_color()) == to_rgba("k")  # one setting: black
        x = np.asarray(line.get_xdata())
        assert x.min() == 0.0 and x.max() == p_max
    assert solid.get_linestyle() == "-" and dashed.get_linestyle() == "--"
    # range: the swing and a margin at each end fill the window exactly, P + D = s + 2 m
    assert np.allclose(solid.get_xdata() + solid.get_ydata(), s + 2 * m)
    # use: the swing is exactly u of the window, P + D = s / u
    assert np.allclose(dashed.get_xdata() + dashed.get_ydata(), s / u)
    band, = _bands(ax)
    assert band.get_facecolor()[0][3] == pytest.approx(0.07)
    p, d = _grid(p_max, top, [(1, 1, s + 2 * m), (1, 1, s / u)])
    fits = (p + d >= s + 2 * m) & (s >= u * (p + d))
    assert fits.any() and (~fits).any()
    assert np.array_equal(_shaded(band, p, d), fits)


def test_window_centred_a_margin_too_wide_for_the_use_criterion_shades_nothing():
    """s + 2 m > s / u: no one fits (s = 50, u = 0.8, m = 8: 66 > 62.5), so no band."""
    ax = _axes()
    figures._boundaries(ax, [50.0], "window_centre", 0.8, 8.0, [1.0, 80.0], 45.0)
    p, d = _grid(80.0, 45.0, [])
    assert not _shaded(_bands(ax)[0], p, d).any()


def test_neutral_the_band_starts_at_each_sides_half_swing_and_ends_at_the_use_boundary():
    ax = _axes()
    s, u, m, top, p_max = 40.0, 0.5, 1.5, 60.0, 90.0
    edge = s / 2 + m  # P and D each at least half the swing and the margin
    figures._boundaries(ax, [s], "neutral", u, m, [1.0, p_max], top)
    solid, dashed = ax.get_lines()
    assert solid.get_label().startswith("_")  # no legend entry unless asked
    assert list(solid.get_xdata()) == [edge, edge, p_max] and list(solid.get_ydata()) == [top, edge, edge]
    assert np.allclose(dashed.get_xdata() + dashed.get_ydata(), s / u)
    assert max(dashed.get_xdata()) == p_max
    band, = _bands(ax)
    v = _band(band)
    assert v[:, 0].min() == pytest.approx(edge) and v[:, 1].min() == pytest.approx(edge)  # at the solid line
    p, d = _grid(p_max, top, [(1, 0, edge), (0, 1, edge), (1, 1, s / u)])
    fits = (p >= edge) & (d >= edge) & (s >= u * (p + d))
    assert fits.any() and (~fits).any()
    assert np.array_equal(_shaded(band, p, d), fits)


def test_the_range_boundary_is_drawn_alike_in_both_mountings_and_thinner_than_the_use_boundary():
    """One legend entry (the last panel's) stands for the range line of either mounting."""
    widths = {}
    for mounting in ("window_centre", "neutral"):
        ax = _axes()
        figures._boundaries(ax, [40.0], mounting, 0.5, 1.0, [1.0, 90.0], 60.0, label=True)
        solid, dashed = ax.get_lines()
        widths[mounting] = (solid.get_linewidth(), solid.get_linestyle(), dashed.get_linewidth())
    assert widths["window_centre"] == widths["neutral"]
    solid_width, style, dashed_width = widths["neutral"]
    assert style == "-" and solid_width < dashed_width


def test_several_settings_take_the_colour_cycle_and_no_use_fraction_draws_no_use_boundary():
    ax = _axes()
    swings, top = (40.0, 55.0, 70.0), 50.0
    figures._boundaries(ax, list(swings), "window_centre", 0.0, 0.0, [1.0, 80.0], top, label=True)
    lines = ax.get_lines()
    assert len(lines) == 3  # the range boundaries only
    assert [to_rgba(ln.get_color()) for ln in lines] == [to_rgba(f"C{k}") for k in range(3)]
    assert [ln.get_label() for ln in lines] == [f"{s:.1f}°: range (solid), use (dashed)" for s in swings]
    for band, s in zip(_bands(ax), swings):  # without a use criterion: every window of at least s, in the plot
        p, d = _grid(80.0, top, [(1, 1, s)])
        assert np.array_equal(_shaded(band, p, d), p + d >= s)


# --- the planes of a run ------------------------------------------------------------------------------

class InMemoryRun:
    """A run's records made in this process (``engine.solve_here``), as people_rows and the
    figure read them from disk."""

    def __init__(self, config):
        self.config = config
        self._records = [{"case": {"first": case.first}, "result": result}
                         for case, result in engine.solve_here("studies.accommodation.study", config)]

    def records(self):
        return iter(self._records)


GROUP_NAMES = ["everyone", "female 20-44", "female 45-69", "male 20-44", "male 45-69"]
#: how each class is drawn and named in the legend, by people.csv's left_out_reason
CLASSES = [((None,), "tab:green", "fitted"), (("range",), "tab:red", "left out: range"),
           (("use",), "tab:blue", "left out: use"), (("between_settings",), "tab:orange", "left out: between settings"),
           (("torque", "stress", "fit"), "black", "left out: torque, stress or fit")]


def test_each_panel_shows_the_people_of_people_csv_by_class_with_their_counts(drawn, monkeypatch):
    shown = 250  # of 300 people in blocks of 120: the cap falls inside the third block
    monkeypatch.setattr(figures, "PLOT_MAX_PEOPLE", shown)
    fixed = InMemoryRun(AccommodationConfig(people=300, seed=3, block_size=120, check_points=360))
    two = InMemoryRun(AccommodationConfig(people=300, seed=3, block_size=120, check_points=360,
                                          settings_mm=(SHORT_MM, PAPER_MM), mounting="neutral",
                                          use_fraction=0.4, end_margin_deg=1.0))
    figures.plot_ankle_planes([("fixed A", fixed), ("two B", two)], "unused", dpi=41)
    (fig, dpi), = drawn
    assert dpi == 41
    axes = np.array(fig.axes).reshape(2, 5)
    everyone = []
    for (title, acc), row in zip([("fixed A", fixed), ("two B", two)], axes):
        rows = list(people_rows(acc))[:shown]
        everyone += rows
        for j, (ax, name) in enumerate(zip(row, GROUP_NAMES)):
            mine = [r for r in rows if j == 0 or f"{r['sex']} {r['age_band']}" == name]
            left = sum(r["fitted"] == "fail" for r in mine)
            want = f"{title}, {name}: {left} of {len(mine)} left out" if j == 0 else \
                f"{name}: {left} of {len(mine)} left out"
            assert ax.get_title() == want
            assert ax.get_xlabel() == "plantarflexion limit P (°)"
            for reasons, colour, label in CLASSES:
                who = [r for r in mine if r["left_out_reason"] in reasons]
                dots = [ln for ln in ax.get_lines() if ln.get_marker() == "."
                        and to_rgba(ln.get_color()) == to_rgba(colour)]
                assert len(dots) == (1 if who else 0)
                if who:
                    assert sorted(zip(dots[0].get_xdata(), dots[0].get_ydata())) == sorted(
                        (r["plantarflexion_deg"], r["dorsiflexion_deg"]) for r in who)
                    assert dots[0].get_label() == (f"{label} ({len(who)})" if j == 0 else dots[0].get_label())
                    assert j == 0 or dots[0].get_label().startswith("_")  # the legend is the first panel's
        counts = [(label, sum(r["left_out_reason"] in reasons for r in rows)) for reasons, _, label in CLASSES]
        assert _legend_texts(row[0]) == [f"{label} ({n})" for label, n in counts if n]
        assert row[0].get_ylabel() == "dorsiflexion limit D (°)"
        swings = setting_swings_deg(acc.config)
        assert _legend_texts(row[-1]) == [f"{s:.1f}°: range (solid), use (dashed)" for s in swings]
    top = max(r["dorsiflexion_deg"] for r in everyone) + 2
    right = max(max(r["plantarflexion_deg"] for r in everyone),
                max(max(setting_swings_deg(a.config)) / a.config.use_fraction + 2 * a.config.end_margin_deg
                    for a in (fixed, two)))
    left = max(1.0, min(r["plantarflexion_deg"] for r in everyone))
    assert axes[0, 0].get_ylim() == pytest.approx((0.0, top)) and axes[1, 4].get_ylim() == pytest.approx((0.0, top))
    assert axes[1, 3].get_xlim() == pytest.approx((left, right))
    assert math.isfinite(right)
