"""`ankle-design tolerance`: is the design robust to how it is built?

Four parts, for one design (default: the paper's 280/104/235/164 mm):

1. **Sensitivities** (:mod:`formulation.sensitivity`, CasADi automatic differentiation):
   d/d(r1..r4, r_E) of the swing, both dead-centre extremes, both transmission-angle
   extremes and the peak input torque (envelope theorem at the polished maximiser), in
   degrees or N m per mm; and the first-order tolerance budget for a swing within
   +-``allowed_deg`` (default 1 deg): one equal tolerance for every link (worst-case
   stack-up, t = 1 / sum |g_i|) and per link with the others exact (1 / |g_i|).
2. **Tolerance Monte Carlo** (numpy, vectorised over the samples): seeded length errors,
   ``uniform`` on [-T_i, T_i] or ``normal`` with sigma_i = T_i / 3 (the tolerance band is
   the +-3 sigma band, the usual reading of a process tolerance), optionally pin clearance;
   the distribution of the swing, the transmission extremes and the peak torque beside the
   first-order prediction (mean = nominal, variance = sum g_i^2 var_i); the probability of
   a swing >= the prototype's measured 84.00 deg (Table 2), for the given tolerance and for
   each class of :data:`TOLERANCE_CLASSES_MM`.
3. **Pin clearance** (``clearance_mm`` = C, the radial play of each pin): modelled as an
   effective-length change (the usual "effective link" model): each link's two pins add
   independent uniform [-C, C] to its length, drawn afresh at each dead centre, so play
   can add to the swing at both ends and differs from turn to turn. The transmission
   angle and the torque are evaluated at the built lengths without play. A goniometer
   zero offset is not modelled: it cancels in Table 2's flexion - extension.
4. **As-built identification** (:mod:`solvers.identify`): the smallest changes, weighted
   by the tolerance per link, that make the model swing the measured 84.00 deg, and the
   same for the volunteer test's 69.14 deg; and each link alone.

Valid input (checked before any work): ``--samples`` in 1..:data:`MAX_SAMPLES` (200 000; the
memory it needs is bounded by the torque over :data:`TORQUE_POINTS` crank angles in chunks
and five tolerance classes of the swing); ``--tolerance-mm`` one value or four, each in (0, :data:`MAX_TOLERANCE_MM`]
(20 mm: four times the coarsest class; beyond it the samples are other linkages, not a
tolerance); ``--clearance-mm`` in [0, :data:`MAX_CLEARANCE_MM`] (5 mm); ``--seed`` in
0..2**32 - 1; ``--allowed-deg`` in (0, 90]; the design and load as for ``analyze``.
Samples that are not crank-rockers (possible only for large tolerances) are counted in
``invalid_samples`` and left out of every statistic.

On the study engine (:mod:`studies.engine`), the cases are the parts: ``budget`` (the
sensitivities, the budgets and the first-order predictions), ``monte-carlo`` (the given
tolerance), one ``class-<j>`` per tolerance class, and the ``as-built`` and ``volunteer``
identifications. With ``--out`` each is a record under ``<out>/records`` (a rerun reuses it;
``--jobs``, ``--scheduler``); without, they are solved in this process. :func:`aggregate`
assembles the one result either way.

The package: this module is the study (config, plan, one case, aggregate, run);
:mod:`.sampling` the computations, :mod:`.outputs` the files and the reproduce section,
:mod:`.cli` the subcommand.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from formulation import paper_values
from formulation.design import Design
from formulation.kinematics import rocker_range
from formulation.sensitivity import design_sensitivity, exact_per_link_budget, tolerance_budget

from .. import engine
from ..command import Arguments, Option, cli
from ..design_options import add_lengths_argument, add_load_arguments, design_from_args
from solvers.json_data import jsonable
from ..engine.provenance import config_digest
from ..validate import MAX_SEED, check_count, check_range, finite_float
from .sampling import (LINK_NAMES, MAX_TOLERANCE_MM, TORQUE_POINTS, first_order, fo_std,
                       identification, monte_carlo, probability_at_least, sigma_mm, stats, tolerance_for_probability)

__all__ = ["ToleranceConfig", "Case", "plan", "solve_case", "aggregate", "run", "LINK_NAMES", "DISTRIBUTIONS",
           "TOLERANCE_CLASSES_MM", "MAX_SAMPLES", "MAX_TOLERANCE_MM", "MAX_CLEARANCE_MM", "MAX_ALLOWED_DEG"]

DISTRIBUTIONS = ("uniform", "normal")
TOLERANCE_CLASSES_MM = (0.1, 0.5, 1.0, 2.0, 5.0)
MAX_SAMPLES = 200_000
MAX_CLEARANCE_MM = 5.0
MAX_ALLOWED_DEG = 90.0
#: the two measured swings the design is identified against (Table 2's mean, the volunteer test)
TARGETS = {"as-built": "TABLE2_MEAN_DEG", "volunteer": "VOLUNTEER_RANGE_DEG"}


def _one_or_four(values, current=None) -> tuple:
    """``--tolerance-mm``: one tolerance for every link, or four (r1..r4)."""
    if len(values) not in (1, 4):
        raise ValueError(f"expected 1 value (all links) or 4 (r1..r4) in mm, got {len(values)}")
    return tuple(values) * (4 if len(values) == 1 else 1)


@dataclass(frozen=True)
class ToleranceConfig(engine.RunsOnExecutor):
    """One tolerance study. Lengths in mm at this edge; see the module docstring for ranges.
    ``jobs`` and ``scheduler`` say where the cases run (:class:`studies.engine.Executor`).
    The fields' metadata are the options of ``ankle-design tolerance`` (:mod:`studies.command`)."""

    design: Design = field(default_factory=Design, metadata=cli(
        Arguments("--lengths", add_lengths_argument), Arguments("--load", add_load_arguments, design_from_args)))
    samples: int = field(default=10_000, metadata=cli(Option(
        "--samples", f"Monte Carlo samples, 1..{MAX_SAMPLES} (at the maximum about 6 s and 0.6 GB) (default: "
        "{default})", type=int)))
    tolerance_mm: tuple = field(default=(0.5, 0.5, 0.5, 0.5), metadata=cli(Option(
        "--tolerance-mm", "length tolerance +-T per link, mm, one value for all or four (r1..r4), each in "
        f"(0, {MAX_TOLERANCE_MM:g}] (default: [0.5])", metavar="T", nargs="+", type=finite_float,
        parse=_one_or_four)))
    distribution: str = field(default="uniform", metadata=cli(Option(
        "--distribution", "length errors uniform on [-T, T], or normal with sigma = T/3 (default: {default})",
        choices=DISTRIBUTIONS)))
    seed: int = field(default=0, metadata=cli(Option(
        "--seed", f"random seed, 0..{MAX_SEED} (default: {{default}})", type=int)))
    clearance_mm: float = field(default=0.0, metadata=cli(Option(
        "--clearance-mm", f"radial pin clearance C, mm, in [0, {MAX_CLEARANCE_MM:g}]: each pin adds uniform [-C, C] "
        "to its link's effective length at each dead centre (default: {default})", metavar="C",
        type=finite_float)))
    allowed_deg: float = field(default=1.0, metadata=cli(Option(
        "--allowed-deg", f"swing tolerance of the budget, +-DEG, in (0, {MAX_ALLOWED_DEG:g}] (default: {{default}})",
        metavar="DEG", type=finite_float)))
    classes_mm: tuple = TOLERANCE_CLASSES_MM
    jobs: int | None = None  # None: the number of cores (used only with records)
    scheduler: str | None = None

    def __post_init__(self):
        check_count("samples", self.samples, 1, MAX_SAMPLES, "Monte Carlo samples")
        check_count("seed", self.seed, 0, MAX_SEED)
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(f"distribution = {self.distribution!r}: expected one of {DISTRIBUTIONS}")
        if len(self.tolerance_mm) != 4:
            raise ValueError(f"tolerance_mm = {self.tolerance_mm!r}: expected 4 values (r1..r4)")
        for t in (*self.tolerance_mm, *self.classes_mm):
            check_range("tolerance_mm", t, 0.0, MAX_TOLERANCE_MM, "mm", lo_open=True)
        check_range("clearance_mm", self.clearance_mm, 0.0, MAX_CLEARANCE_MM, "mm")
        check_range("allowed_deg", self.allowed_deg, 0.0, MAX_ALLOWED_DEG, "deg", lo_open=True)
        self.executor  # validates jobs and scheduler


@dataclass(frozen=True)
class Case:
    part: str  # "budget", "monte-carlo", "class", "as-built" or "volunteer"
    index: int = 0  # the tolerance class, for part "class"

    @property
    def name(self) -> str:
        return f"class-{self.index}" if self.part == "class" else self.part


def plan(config: ToleranceConfig) -> list[Case]:
    return [Case("budget"), Case("monte-carlo"), *(Case("class", j) for j in range(len(config.classes_mm))),
            *(Case(name) for name in TARGETS)]


#: Every field of the config is part of a record's settings key but where the cases run
#: (:data:`~studies.engine.provenance.WHERE_CASES_RUN`).
NOT_IN_SETTINGS_KEY = ()


def settings_key(config: ToleranceConfig) -> str:
    """What a record depends on: every setting but where the cases run."""
    return config_digest(config, NOT_IN_SETTINGS_KEY)


def _budget(config: ToleranceConfig) -> dict:
    """The sensitivities, the budgets and every first-order prediction (of the given
    tolerance and of each class)."""
    design = config.design
    sens = design_sensitivity(design)
    swing_grad = sens.per_mm("rocker_range")
    budget = tolerance_budget(swing_grad, config.allowed_deg)
    # the budget is first order: the exact swing change at the worst corner, both ways
    corner = np.sign(swing_grad[:4]) * budget["equal_mm"] / 1000.0
    r_nom = design.lengths.as_array()
    budget["exact_change_at_corner_deg"] = [
        math.degrees(float(rocker_range(*(r_nom + k * corner)) - rocker_range(*r_nom))) for k in (1, -1)]
    budget["exact_per_link_mm"] = exact_per_link_budget(r_nom, config.allowed_deg, search_mm=MAX_TOLERANCE_MM)
    fo = first_order(sens, config.tolerance_mm, config.distribution, config.clearance_mm)
    nominal = sens.values_edge()
    stack = float(np.sum(np.abs(swing_grad[:4])))
    return {
        "nominal": nominal,
        "theta2_peak_torque_deg": math.degrees(sens.theta2_peak_rad) % 360.0,
        "sensitivity_deg_per_mm": [float(v) for v in swing_grad[:4]],
        "sensitivities_per_mm": sens.table_per_mm(),
        "tolerance_budget_mm": budget,
        "first_order": {q: fo[q] for q in ("rocker_range", "transmission_min", "transmission_max", "peak_torque")},
        "classes": [{"first_order_std_deg": fo_std(sens, t, config.distribution, config.clearance_mm),
                     "worst_case_range_deg": nominal["rocker_range"] + t * stack} for t in config.classes_mm],
        "tolerance_for_p05_mm": tolerance_for_probability(sens, paper_values.TABLE2_MEAN_DEG, 0.05,
                                                          config.distribution),
    }


def _monte_carlo(config: ToleranceConfig) -> dict:
    design = config.design
    mc = monte_carlo(design.lengths.as_mm(), design.load, config.samples, config.tolerance_mm, config.distribution,
                     config.seed, config.clearance_mm)
    p = probability_at_least(mc["rocker_range_deg"], paper_values.TABLE2_MEAN_DEG)
    return {"range": stats(mc["rocker_range_deg"]), "transmission_min": stats(mc["transmission_min_deg"]),
            "transmission_max": stats(mc["transmission_max_deg"]), "peak_torque": stats(mc["peak_torque_nm"]),
            "p": p["p"], "ci95": p["ci95"], "invalid_samples": int(np.sum(~mc["valid"]))}


def _tolerance_class(config: ToleranceConfig, j: int) -> dict:
    """Every link at the class's +-t, the errors from the class's own stream ``[seed, j+1]``."""
    design, t = config.design, config.classes_mm[j]
    cls = monte_carlo(design.lengths.as_mm(), design.load, config.samples, [t] * 4, config.distribution,
                      [config.seed, j + 1], config.clearance_mm, torque=False)
    p = probability_at_least(cls["rocker_range_deg"], paper_values.TABLE2_MEAN_DEG)
    return {"range": stats(cls["rocker_range_deg"]), "p": p["p"], "ci95": p["ci95"],
            "invalid_samples": int(np.sum(~cls["valid"]))}


def solve_case(case: Case, config: ToleranceConfig, cache: dict) -> dict:
    if case.part == "budget":
        return _budget(config)
    if case.part == "monte-carlo":
        return _monte_carlo(config)
    if case.part == "class":
        return _tolerance_class(config, case.index)
    target = getattr(paper_values, TARGETS[case.part])
    return identification(config.design.lengths.as_mm(), target, config.tolerance_mm)


def aggregate(records, config: ToleranceConfig) -> dict:
    """The study's one result (JSON data) from its cases' records (each found by its name)."""
    results = {r["name"]: r["result"] for r in records}
    design = config.design
    b, mc = results["budget"], results["monte-carlo"]
    fo = b["first_order"]
    classes = []
    for j, t in enumerate(config.classes_mm):
        cls, pred = results[f"class-{j}"], b["classes"][j]
        classes.append({"tolerance_mm": float(t), "range_mean_deg": cls["range"]["mean"],
                        "range_std_deg": cls["range"]["std"], **pred,
                        "p_range_at_least_measured": cls["p"], "p_ci95": cls["ci95"],
                        "invalid_samples": cls["invalid_samples"]})
    return jsonable({
        "lengths_mm": design.lengths.as_mm(),
        "load": {"force_n": design.load.force_n, "direction_deg": design.load.direction_deg,
                 "arm_mm": 1000 * design.load.arm_m},
        "config": {"samples": config.samples, "tolerance_mm": list(config.tolerance_mm),
                   "distribution": config.distribution,
                   "sigma_mm": sigma_mm(config.tolerance_mm, config.distribution).tolist(),
                   "seed": config.seed, "clearance_mm": config.clearance_mm, "allowed_deg": config.allowed_deg,
                   "torque_points": TORQUE_POINTS},
        "nominal": b["nominal"],
        "theta2_peak_torque_deg": b["theta2_peak_torque_deg"],
        "sensitivity_deg_per_mm": b["sensitivity_deg_per_mm"],
        "sensitivities_per_mm": b["sensitivities_per_mm"],
        "tolerance_budget_mm": b["tolerance_budget_mm"],
        "range_mean_deg": mc["range"]["mean"],
        "range_std_deg": mc["range"]["std"],
        "first_order_mean_deg": fo["rocker_range"]["mean"],
        "first_order_std_deg": fo["rocker_range"]["std"],
        "range": mc["range"],
        **{q: {**mc[q], "first_order_std": fo[q]["std"]} for q in ("transmission_min", "transmission_max",
                                                                   "peak_torque")},
        "measured_range_deg": paper_values.TABLE2_MEAN_DEG,
        "measured_std_deg": paper_values.TABLE2_STD_DEG,
        "p_range_at_least_measured": mc["p"],
        "p_range_at_least_measured_ci95": mc["ci95"],
        "invalid_samples": mc["invalid_samples"],
        "classes": classes,
        "tolerance_for_p05_mm": b["tolerance_for_p05_mm"],
        "as_built": results["as-built"],
        "volunteer": results["volunteer"],
    })


def run(config: ToleranceConfig, out_dir=None, progress: bool = False) -> dict:
    """The study's result. With ``out_dir``, on the engine: each case a record under
    ``<out_dir>/records``, reused by a rerun with the same settings and code; without, each
    case solved in this process and nothing written."""
    if out_dir is None:  # in this process, nothing written; a case that raises raises here
        records = engine.run(__name__, config).records
    else:
        records = engine.run(__name__, config, out_dir, config.executor, progress=progress).records
        failed = [r["name"] for r in records if r["status"] != "ok"]
        if failed:
            first = next(r for r in records if r["status"] != "ok")
            raise RuntimeError(f"tolerance: {len(failed)} case(s) failed ({', '.join(failed)}): {first['error']}")
    return aggregate(records, config)
