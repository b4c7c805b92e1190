"""``DesignResult.to_dict`` writes each field once, without a deep copy of the rows it leaves
out: the same JSON, to the byte, as the path it replaced (``dataclasses.asdict`` of every
field, the derived values added, the rows popped, then NaN and inf made None), on real
results of each solver, with and without the rows, NaN and inf included."""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from formulation.problem import ProblemConfig
from solvers.de import solve_de, solve_paper_de
from solvers.exchange import ExchangeDesignSolver
from solvers.ipopt import IpoptDesignSolver
from solvers.sqp import SqpDesignSolver

CONFIG = ProblemConfig(objective="transmission", points=36)


def _replaced_path():
    """``asdict_path(result, with_constraints)``: ``to_dict`` as it stood at 9da4fb9, kept in
    the benchmark that times the two (benchmarks/bench_result_dict.py)."""
    path = next(p / "benchmarks" for p in Path(__file__).resolve().parents if (p / "benchmarks").is_dir())
    spec = importlib.util.spec_from_file_location("bench_result_dict", path / "bench_result_dict.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.asdict_path


asdict_path = _replaced_path()


@pytest.fixture(scope="module")
def results() -> dict:
    """Real results of each solver: verified ones, a failed one (one iteration, off the
    crank-rocker region) and one without an optimum; and one with NaN, inf and numpy
    numbers planted in every kind of field."""
    ipopt = IpoptDesignSolver(CONFIG)
    out = {
        "ipopt": ipopt.solve([250, 110, 230, 170]),
        "ipopt-failed": IpoptDesignSolver(CONFIG, ipopt_options={"ipopt.max_iter": 1}).solve([120, 150, 130, 140]),
        "sqp": SqpDesignSolver(CONFIG).solve([250, 110, 230, 170]),
        "exchange": ExchangeDesignSolver(CONFIG).solve([250, 110, 230, 170]),
        "de": solve_de(CONFIG, seed=0, maxiter=5, popsize=5),
        "paper-de": solve_paper_de("intended", ProblemConfig(objective="paper", points=36), seed=0, maxiter=5),
        "no-optimum": IpoptDesignSolver(dataclasses.replace(CONFIG, time_ratio_bounds=(1.0, 1.0))).solve(
            [250, 110, 230, 170]),
    }
    base = out["ipopt"]
    out["planted"] = dataclasses.replace(
        base, fun=math.inf, x0=(np.float64(250.0), np.nan, 230.0, 170.0), seed=np.int64(7),
        max_violation=-math.inf, rocker_range_deg=math.nan, transmission_angle_extremes_deg=(np.float32(30.5), math.inf),
        constraints={**base.constraints, "grashof": [math.nan, -math.inf, np.float64(0.25)]},
        extra={**base.extra, "array": np.array([1.0, np.nan, np.inf]), "ints": (np.int32(3), 4),
               "nested": {"a": [math.nan, {"b": np.float64(-math.inf)}]}, "flag": True, "none": None})
    return out


@pytest.mark.parametrize("with_constraints", [False, True])
@pytest.mark.parametrize("name", ["ipopt", "ipopt-failed", "sqp", "exchange", "de", "paper-de", "no-optimum",
                                  "planted"])
def test_to_dict_is_the_asdict_path_to_the_byte(results, name, with_constraints):
    result = results[name]
    new, old = result.to_dict(with_constraints), asdict_path(result, with_constraints)
    assert json.dumps(new, allow_nan=False) == json.dumps(old, allow_nan=False)
    assert ("constraints" in new) is with_constraints
    if with_constraints:  # rows to compare: a real result's every group
        assert new["constraints"] and set(new["constraints"]) == set(result.constraints)


def test_the_real_results_hold_what_the_comparison_needs(results):
    """The cases are what their names say: verified and failed solves, NaN and inf in the rows."""
    assert results["ipopt"].success and results["sqp"].success and results["exchange"].success
    assert not results["ipopt-failed"].success and results["no-optimum"].status == "no_optimum"
    assert results["ipopt"].extra["lam_g"] and results["ipopt"].constraints
    planted = results["planted"].to_dict(with_constraints=True)
    assert planted["fun"] is None and planted["constraints"]["grashof"] == [None, None, 0.25]
    assert planted["extra"]["array"] == [1.0, None, None] and planted["seed"] == 7
