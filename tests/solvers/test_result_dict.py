"""``DesignResult.to_dict`` writes each field once, without a deep copy of the rows it leaves
out: the same JSON, to the byte, as the path it replaced (``dataclasses.asdict`` of every
field, the derived values added, the rows popped, then NaN and inf made None), on real
results of each solver, with and without the rows, NaN and inf included. And the cohort
device's ``MultiSettingResult``, built on the same fields and ``to_dict``, writes the keys and
values its own ``to_dict`` wrote before."""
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
    """The benchmark that times the two paths (benchmarks/bench_result_dict.py), which keeps
    ``to_dict`` as it stood at 9da4fb9 (``asdict_path``) and its JSON cleaning."""
    path = next(p / "benchmarks" for p in Path(__file__).resolve().parents if (p / "benchmarks").is_dir())
    spec = importlib.util.spec_from_file_location("bench_result_dict", path / "bench_result_dict.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


REPLACED = _replaced_path()
asdict_path = REPLACED.asdict_path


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


# --- the cohort device's result: the same fields and to_dict ------------------------------------------

def multi_setting_asdict_path(result, with_constraints: bool) -> dict:
    """``MultiSettingResult.to_dict`` as it stood at 9da4fb9, its own copy of the fields."""
    d = dataclasses.asdict(result)
    if not with_constraints:
        for s in d["settings"]:
            s.pop("constraints")
    d.update(common_mm=list(result.common_mm), cranks_mm=list(result.cranks_mm), max_violation=result.max_violation,
             max_hand_torque_nm=result.max_hand_torque_nm)
    return REPLACED._finite_or_none(d)


@pytest.fixture(scope="module")
def multi_setting_results() -> dict:
    """Real solves of a two-setting device: verified (a loose hand capacity), failed (a
    capacity no setting meets), the multistart's best; and one with NaN and inf planted."""
    from formulation.design import Design
    from solvers.multi_setting import MultiSettingSolver

    solver = MultiSettingSolver(ProblemConfig(objective="compact", points=24, lower_mm=50.0, upper_mm=300.0), 2,
                                compile=False)
    x0 = solver.starts([40.0, 60.0], 2, seed=0)[0]
    out = {"verified": solver.solve(x0, [40.0, 60.0], Design(), 1000.0, seed=0),
           "failed": solver.solve(x0, [40.0, 60.0], Design(), 0.5, seed=0),
           "multistart": solver.solve_multistart([40.0, 60.0], Design(), 1000.0, n_starts=2)}
    s = out["verified"].settings[0]
    out["planted"] = dataclasses.replace(out["verified"], fun=math.nan, settings=(
        dataclasses.replace(s, max_violation=math.inf, worst_group=None, lengths_mm=(np.float64(280.0), math.nan),
                            constraints={**s.constraints, "grashof": [math.inf, np.float64(-0.5)]}),
        *out["verified"].settings[1:]))
    return out


@pytest.mark.parametrize("with_constraints", [False, True])
@pytest.mark.parametrize("name", ["verified", "failed", "multistart", "planted"])
def test_the_cohort_device_s_to_dict_keeps_its_keys_and_values(multi_setting_results, name, with_constraints):
    result = multi_setting_results[name]
    new, old = result.to_dict(with_constraints), multi_setting_asdict_path(result, with_constraints)
    assert new == old
    assert json.dumps(new, sort_keys=True, allow_nan=False) == json.dumps(old, sort_keys=True, allow_nan=False)
    assert all(("constraints" in s) is with_constraints for s in new["settings"])


def test_the_cohort_device_s_cases_are_what_they_say(multi_setting_results):
    r = multi_setting_results
    assert r["verified"].success and r["multistart"].success and not r["failed"].success
    assert len(r["verified"].settings) == 2 and r["verified"].settings[0].constraints
    planted = r["planted"].to_dict(with_constraints=True)
    assert planted["fun"] is None and planted["max_violation"] is None
    assert planted["settings"][0]["constraints"]["grashof"] == [None, -0.5]
