"""Start points for IPOPT (solvers.starts): every start a crank-rocker with the configured
margin, inside the length box, reproducible from its seed and different across seeds."""
import numpy as np
import pytest

from formulation.design import LinkLengths
from formulation.grashof import GrashofClass, classify, crank_rotation_margins
from formulation.problem import ProblemConfig
from solvers.starts import crank_rocker_starts


@pytest.mark.parametrize("config", [
    ProblemConfig(),
    ProblemConfig(lower_mm=150.0, upper_mm=250.0, grashof_margin_mm=5.0),
    ProblemConfig(lower_mm=20.0, upper_mm=400.0),
], ids=["default", "narrow-box-5mm-margin", "wide-box"])
def test_starts_are_crank_rockers_inside_the_box(config):
    starts = crank_rocker_starts(300, config, seed=7)
    assert starts.shape == (300, 4)
    assert np.all(np.isfinite(starts))
    assert np.all(starts >= config.lower_mm) and np.all(starts <= config.upper_mm)
    margins = np.stack(crank_rotation_margins(*starts.T))
    assert np.all(margins > config.grashof_margin_mm)
    # the independent classifier (shortest + longest vs the other two, crank shortest)
    assert all(classify(LinkLengths.from_mm(*x)) is GrashofClass.CRANK_ROCKER for x in starts)


def test_starts_reproducible_per_seed():
    config = ProblemConfig()
    a = crank_rocker_starts(50, config, seed=3)
    b = crank_rocker_starts(50, config, seed=3)
    np.testing.assert_array_equal(a, b)
    # a longer request from the same seed begins with the same starts (one sampler stream)
    np.testing.assert_array_equal(crank_rocker_starts(80, config, seed=3)[:50], a)


def test_starts_differ_across_seeds_and_are_distinct():
    config = ProblemConfig()
    sets = [crank_rocker_starts(50, config, seed=s) for s in range(4)]
    for i in range(4):
        assert len(np.unique(sets[i], axis=0)) == 50
        for j in range(i):
            # no start shared between two seeds
            d = np.linalg.norm(sets[i][:, None, :] - sets[j][None, :, :], axis=-1)
            assert d.min() > 1e-6


def test_starts_spread_over_the_crank_rocker_region():
    # scrambled Sobol points: the kept starts reach across the box in every length, not
    # clustered in one corner (the crank is the shortest link, so it stays lower)
    config = ProblemConfig()
    starts = crank_rocker_starts(200, config, seed=0)
    spread = starts.max(axis=0) - starts.min(axis=0)
    assert np.all(spread[[0, 2, 3]] > 0.8 * (config.upper_mm - config.lower_mm))
    assert spread[1] > 0.4 * (config.upper_mm - config.lower_mm)


def test_fixed_ground_sets_r1():
    config = ProblemConfig(ground_mm=280.0)
    starts = crank_rocker_starts(40, config, seed=1)
    np.testing.assert_array_equal(starts[:, 0], 280.0)
    assert np.all(np.stack(crank_rotation_margins(*starts.T)) > config.grashof_margin_mm)


def test_bad_count_is_an_error():
    with pytest.raises(ValueError, match="at least one start"):
        crank_rocker_starts(0, ProblemConfig())
