"""Differential evolution: the paper's DE (population 50, the printed and intended readings
of eqs 24-31) and DE on our constrained problem (same seed -> same result; success implies
fine-grid feasibility, re-checked here independently; agreement with IPOPT on well-posed
objectives within stated tolerances)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import independent
from test_population import EDGE_MM
from formulation.cycle import crank_grid
from formulation.design import Design, LinkLengths
from formulation.grashof import GrashofClass, classify
from formulation.kinematics import rocker_range
from formulation.problem import ProblemConfig, evaluate_rows, parameter_vector, violation
from formulation import paper_model as pm, population
from solvers import de
from solvers.de import constrained, paper
from solvers.verify import VERIFY_TOLERANCE, verify

PAPER_MM = np.array([280.0, 104.0, 235.0, 164.0])
# Tolerances of the DE-versus-IPOPT agreement: DE keeps the range equality within a band of
# RANGE_BAND (5e-5 relative), which buys it up to ~1e-4 relative objective; the designs are
# then within hundredths of a millimetre (measured 0.008-0.011 mm).
AGREE_OBJECTIVE_RTOL = 2e-4
AGREE_LENGTHS_ATOL_MM = 0.1


def independent_check(lengths_mm, config: ProblemConfig, tol: float = VERIFY_TOLERANCE):
    """Feasibility recomputed apart from solvers.verify: a different fine grid (0.01 deg,
    offset by half a step), the closed-form range, Grashof by classification, the bounds."""
    r = np.asarray(lengths_mm, dtype=float) / 1000.0
    assert classify(LinkLengths(*r)) is GrashofClass.CRANK_ROCKER
    assert np.all(r >= config.lower_mm / 1000 - 1e-12) and np.all(r <= config.upper_mm / 1000 + 1e-12)
    target = math.radians(config.target_range_deg)
    assert abs(float(rocker_range(*r)) - target) / target <= tol
    n = 36000
    theta2 = (np.arange(n) + 0.5) * (2 * np.pi / n)
    p = parameter_vector(config, Design())
    rows = evaluate_rows(r, p, config, theta2)
    for group, values in rows.items():
        assert np.all(np.isfinite(values)), group
        assert float(np.max(violation(group, values))) <= tol, group


# --- the paper's DE ----------------------------------------------------------------------------

def test_paper_population_is_exactly_50():
    config = ProblemConfig(objective="paper", points=36)
    calls = []
    fn = paper.PaperPseudoObjective("intended", crank_grid(36), config)

    def spy(x):
        calls.append(np.shape(x))
        return fn(x)

    # the same init the solver uses, through scipy directly, to see the first population
    from scipy.optimize import differential_evolution
    init = paper.paper_population(0, [(100.0, 300.0)] * 4)
    assert init.shape == (50, 4)
    res = differential_evolution(spy, [(100.0, 300.0)] * 4, init=init, maxiter=3, polish=False,
                                 vectorized=True, updating="deferred", seed=0)
    assert calls[0] == (4, 50) and all(c == (4, 50) for c in calls)
    assert res.population.shape == (50, 4)
    r = de.solve_paper_de("printed", config, seed=0, maxiter=20)
    assert r.extra["population"] == de.PAPER_POPULATION == 50
    assert r.nfev == 50 * (r.nit + 1)  # every generation evaluates exactly 50 individuals


@pytest.fixture(scope="module")
def paper_runs():
    config = ProblemConfig(objective="paper", points=72)
    return {reading: [de.solve_paper_de(reading, config, seed=s) for s in (0, 1)] for reading in pm.PAPER_READINGS}


def test_paper_readings_find_what_the_docstring_says(paper_runs):
    for r in paper_runs["printed"]:
        t = r.extra["terms"]
        assert r.solver == "de-paper-printed"
        assert t["FO"] < 1e-6  # the rocker folds onto the ground line
        assert t["rocker_swing_deg"] < 65.0  # printed h2 drives the range down from 80 deg
        assert r.extra["grashof"] != "crank-rocker" and not r.success and math.isinf(r.max_violation)
    for r in paper_runs["intended"]:
        t = r.extra["terms"]
        x = np.array(r.x)
        assert r.solver == "de-paper-intended" and r.extra["grashof"] == "crank-rocker"
        assert abs(t["rocker_swing_deg"] - 80.0) < 1.0
        # FO is the folded dead centre's interior angle (closed form; the 5 deg grid's
        # minimum lies above it by at most a few hundredths of a degree), far below the
        # paper design's 16.33 deg
        fo = independent.interior_extremes_deg(*(x / 1000))[0]
        assert fo - 1e-9 <= t["FO"] <= fo + 0.1 and t["FO"] < 16.33 / 2
        # soft penalties: slightly outside the true transmission band, honestly a failure
        v, _ = independent.worst(x, ProblemConfig(objective="paper"))
        assert not r.success and v > VERIFY_TOLERANCE
        # the pseudo-objective depends on the length ratios only: a scaled copy scores the same
        scaled = pm.paper_terms(np.c_[x, 1.3 * x], "intended", crank_grid(72))["F"]
        assert scaled[0] == pytest.approx(scaled[1], rel=1e-9)
    # one shape, any scale: the two seeds find similar linkages
    a, b = (np.array(r.x) for r in paper_runs["intended"])
    np.testing.assert_allclose(a / a[0], b / b[0], atol=5e-3)
    for reading, runs in paper_runs.items():
        for r in runs:  # neither recovers the paper's design
            assert np.linalg.norm(np.array(r.x) - PAPER_MM) > 50.0
            assert r.extra["pseudo_objective"] < pm.paper_terms(PAPER_MM[:, None], reading, crank_grid(72))["F"][0]


def test_paper_de_same_seed_same_result(paper_runs):
    again = de.solve_paper_de("intended", ProblemConfig(objective="paper", points=72), seed=0)
    first = paper_runs["intended"][0]
    assert again.x == first.x and again.nfev == first.nfev and again.extra["terms"] == first.extra["terms"]


def test_paper_reading_is_validated():
    with pytest.raises(ValueError, match="reading"):
        de.solve_paper_de("literal", ProblemConfig(objective="paper", points=36))


# --- DE on our problem --------------------------------------------------------------------------

def test_group_violations_handle_nan_and_match_the_rows():
    config = ProblemConfig(points=90)
    p = parameter_vector(config, Design())
    theta2 = crank_grid(90)
    # the paper's design; a triple rocker (s + l = 250 > p + q = 220) that cannot assemble
    # near theta2 = 0 (|r3 - r4| = 40 > r1 - r2 = 10); four equal links
    x = np.array([PAPER_MM, [110.0, 100.0, 150.0, 110.0], [100.0, 100.0, 100.0, 100.0]]).T
    v = constrained.group_violations(x, p, config, theta2)
    assert set(v) == set(de.DE_GROUPS)
    for g, vals in v.items():
        assert vals.shape == (3,) and np.all(np.isfinite(vals)) and np.all(vals >= 0), g
    rows = evaluate_rows(PAPER_MM / 1000, p, config, theta2)
    for g in de.DE_GROUPS:
        assert v[g][0] == pytest.approx(float(np.max(violation(g, rows[g]))), abs=1e-15)
    # a linkage that does not assemble is infeasible in every group the model cannot evaluate
    assert v["grashof"][1] > 0 and v["transmission_min"][1] == de.NAN_VIOLATION
    assert v["grashof"][2] > 0 and v["rocker_range"][2] > 0  # a change point is never feasible


DE_OPTIMUM_MM = np.array([280.0, 100.0, 253.36775624747634, 155.57885498788727])  # transmission, seed 5


@pytest.mark.parametrize("objective, points, ground_mm, measure", [
    ("transmission", 90, 280.0, "eigenvalue"), ("torque", 36, 280.0, "eigenvalue"),
    ("transmission", 72, None, "jacobian"), ("torque", 90, None, "eigenvalue"),
    ("compact", 36, 280.0, "jacobian")])
def test_fast_group_violations_are_the_reference_bit_for_bit(objective, points, ground_mm, measure):
    """The DE's one-model-per-population path against the straightforward one on random
    populations: linkages that do not assemble (NaN rows), edge cases, and designs near an
    optimum (many feasible, so the objective it leaves for scipy is checked too)."""
    config = ProblemConfig(objective=objective, points=points, ground_mm=ground_mm, singularity_measure=measure)
    p = parameter_vector(config, Design())
    theta2 = crank_grid(points)
    rng = np.random.default_rng(points)
    x = np.hstack([EDGE_MM, rng.uniform(100.0, 300.0, (4, 40)),
                   DE_OPTIMUM_MM[:, None] + rng.normal(0.0, 3.0, (4, 40)),
                   PAPER_MM[:, None] + rng.normal(0.0, 2.0, (4, 20))])
    if ground_mm is not None:
        x[0] = ground_mm
    checked = 0
    for band in (de.RANGE_BAND, 1.0):  # a wide band makes many near-optimal designs feasible
        ref = constrained.group_violations(x, p, config, theta2, band)
        fast, values, given = constrained.fast_group_violations(x, p, config, theta2, band, objective)
        assert list(fast) == list(ref)
        for g in ref:
            np.testing.assert_array_equal(fast[g], ref[g], err_msg=g)
            np.testing.assert_array_equal(np.signbit(fast[g]), np.signbit(ref[g]), err_msg=g)
        assert any(np.any(ref[g] == de.NAN_VIOLATION) for g in population.PER_ANGLE_GROUPS)  # NaN rows were there
        feasible = ~(sum(ref.values()) > 0)  # scipy's test
        if objective in ("transmission", "torque"):
            np.testing.assert_array_equal(given, feasible)
            with np.errstate(all="ignore"):
                np.testing.assert_array_equal(values[given], population.objective_columns(x[:, given], p, objective, theta2))
            checked += int(given.sum())
        else:
            assert not given.any()
    assert objective not in ("transmission", "torque") or checked > 10


@pytest.mark.parametrize("objective", ["transmission", "torque", "paper"])
def test_fast_de_run_is_the_reference_run(objective):
    """A seeded DE run with the fast functions takes the same path as with the reference
    ones: the same x, objective, generations and evaluations, bit for bit."""
    config = ProblemConfig(objective=objective, points=36, ground_mm=280.0)
    runs = [de.solve_de(config, seed=3, maxiter=150, popsize=8, fast=fast) for fast in (True, False)]
    a, b = (dataclasses.replace(r, wall_time_s=0.0) for r in runs)
    assert a.x == b.x and a.fun == b.fun and a.nit == b.nit and a.nfev == b.nfev
    assert a == b


@pytest.fixture(scope="module")
def de_runs():
    out = {}
    for objective in ("compact", "transmission"):
        config = ProblemConfig(objective=objective, points=90, ground_mm=280.0)
        out[objective] = (config, de.solve_de(config, seed=0))
    return out


def test_same_seed_same_de_result(de_runs):
    config, first = de_runs["compact"]
    again = de.solve_de(config, seed=0)
    assert again.x == first.x and again.fun == first.fun and again.nfev == first.nfev and again.nit == first.nit
    other = de.solve_de(config, seed=1)
    assert other.nfev != first.nfev or other.x != first.x


def test_de_success_is_feasible_on_the_fine_grid(de_runs):
    for objective, (config, r) in de_runs.items():
        assert r.success and r.converged, r.message
        assert r.max_violation <= VERIFY_TOLERANCE
        check = verify(r.x, config)
        assert check.feasible and check.fun == pytest.approx(r.fun)
        independent_check(r.x, config)
        assert r.rocker_range_deg == pytest.approx(80.0, rel=de.RANGE_BAND * 1.0001)


def test_de_counts_individuals_not_calls(de_runs):
    _, r = de_runs["compact"]
    pop = r.extra["population"]
    assert pop == 64  # 15 x 3 free variables, rounded up to a power of two by the Sobol init
    # whole populations, plus scipy's few single-point probes of the constraint (init, result)
    assert r.nfev >= pop * (r.nit + 1) and r.nfev % pop <= 4
    assert r.extra["scipy_nfev"] < r.nfev / 10  # scipy counts vectorised calls


def test_de_failure_is_reported_not_raised():
    config = ProblemConfig(objective="compact", points=36, target_range_deg=175.0)
    r = de.solve_de(config, seed=0, maxiter=30)
    assert not r.success and r.max_violation > VERIFY_TOLERANCE
    assert "fine-grid" in r.message or not r.converged


@pytest.fixture(scope="module")
def ipopt_reference():
    from solvers.ipopt import IpoptDesignSolver
    from solvers.multistart import best_of_starts

    out = {}
    for objective in ("compact", "transmission"):
        config = ProblemConfig(objective=objective, points=90, ground_mm=280.0)
        out[objective] = best_of_starts(IpoptDesignSolver(config), config, Design(), seed=0, n_starts=4)
    return out


def test_de_agrees_with_ipopt_on_well_posed_objectives(de_runs, ipopt_reference):
    for objective, (config, r) in de_runs.items():
        ref = ipopt_reference[objective]
        assert ref.success
        assert r.fun == pytest.approx(ref.fun, rel=AGREE_OBJECTIVE_RTOL)
        np.testing.assert_allclose(r.x, ref.x, atol=AGREE_LENGTHS_ATOL_MM)
        # DE's edge over IPOPT is bounded by what its range band buys
        assert r.fun >= ref.fun * (1 - AGREE_OBJECTIVE_RTOL)
