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

from studies.accommodation import figures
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
