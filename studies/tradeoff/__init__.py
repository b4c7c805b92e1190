"""`ankle-design tradeoff`: the Pareto front of two objectives under the design constraints,
by the epsilon-constraint method, every point verified on the 0.01 deg grid.

A designer does not have one objective: the paper's device is to be small, light to turn and
smooth on the ankle, and each of those costs transmission quality. For objectives A and B
(any two of :data:`formulation.problem.ALL_OBJECTIVES`) the front is found as a sequence of
NLP solves:

1. **anchors** (:mod:`.anchors`, one engine case each): A's own optimum A* and B's own
   optimum B*, each the best verified design of ``starts`` generated starts. B ranges over
   [B(B*), B(A*)] on the front (the price of A's optimum in B, and B's best).
2. **chains** (:mod:`.chains`): K values of epsilon spread evenly over that range; the two
   ends are the anchors themselves, each interior value is one NLP: minimise A subject to
   B <= epsilon (``ProblemConfig.limit_objective``, the ``objective_limit`` rows) and every
   design constraint. The interior values are cut into ``chains`` runs of consecutive
   epsilon, each run one engine case: its first point starts from B* (which meets every
   limit epsilon >= B(B*), so the start is feasible), every next point is warm-started from
   its neighbour (its design and multipliers: the neighbour's design meets the looser limit
   too). A point whose solve does not end verified is solved again from A* and from B*; a
   point whose only failure is B peaking between the NLP's grid angles above epsilon (the
   fine-grid check sees it, the grid does not) is solved again with the limit lowered by
   1.25 times the excess, at most :data:`BACK_OFF_TRIES` times, and records the limit it used.
   A third kind of case places a reference design (the paper's, by default) against the
   front: the best A at the reference's own value of B.
3. **the front** (:mod:`.front`, pure over the records): the verified points, each with both
   objectives on the fine grid, dominated points removed (another point at least as good in
   both, better in one beyond a relative 1e-9), sorted by B; its knee (the point farthest
   from the line through the two ends, both objectives scaled to the front's ranges); the
   reference's distance to the front in each direction.

Why chains, not one case per point: the engine runs cases independently (on other
processes, or machines), and a warm start needs its neighbour's answer. A chain is the unit
that keeps both: inside it each point starts from the one before, and different chains run
at once. The front depends on ``chains`` (which neighbour a point starts from), never on
``jobs`` or the executor: the same command gives the same records everywhere. One chain
(``chains = 1``) is the plain sequential sweep.

Records, resume, ``--jobs``, ``--scheduler``: the engine's; the anchors are recorded first
(``records/anchor-*.json``), then the chains (``records/chain-*.json``); a rerun reuses every
finished record with the same settings and code. Outputs (:mod:`.outputs`): ``tradeoff.json``,
``front.csv``, ``tradeoff.tex`` and ``front.{png,pdf}``.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from typing import Literal

from formulation.design import Design, LinkLengths
from formulation.problem import ALL_OBJECTIVES, MAX_POINTS, ProblemConfig
from solvers.registry import NLP_SOLVERS

from .. import engine
from ..command import Option, cli, length_or_free
from ..validate import MAX_SEED, MAX_STARTS, finite_float

MAX_FRONT_POINTS = 200
MAX_CHAINS = 64
#: how often a point whose only violation is its limit between grid angles is solved again, and
#: by how many times the fine grid's excess over the limit the limit is lowered each time (the
#: grid's underestimate of B barely changes between such neighbouring solves, so a little more
#: than the excess lands just inside the limit)
BACK_OFF_TRIES = 3
BACK_OFF_FACTOR = 1.25
PAPER_LENGTHS_MM = tuple(LinkLengths.paper().as_mm())


def _whole(owner, name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{owner}.{name} = {value!r}: expected a whole number in {lo}..{hi}")


def _reference(values, current=None):
    """``--reference-mm``: four lengths in mm, or ``none`` (None)."""
    if values == ["none"]:
        return None
    try:
        lengths = tuple(finite_float(v) for v in values)
    except argparse.ArgumentTypeError:
        lengths = ()
    if len(lengths) != 4:
        raise ValueError("expected four finite lengths in mm, or 'none'")
    return lengths


@dataclass(frozen=True)
class TradeoffConfig(engine.RunsOnExecutor):
    """Settings of the trade-off study; units in the names. Validated on construction. The
    fields' metadata are the options of ``ankle-design tradeoff`` (:mod:`studies.command`).

    ``objectives`` (A, B): A is minimised with B held to each limit; ``points`` K, the front's
    points (2..200) including its two ends; ``grid_points`` the NLP's crank grid (8..3600);
    ``starts`` (1..100) the generated starts of each anchor; ``chains`` (1..64, at most the
    K - 2 interior points) the runs the sweep is cut into; ``reference_mm`` the design placed
    against the front (None: none); the design constraints as ProblemConfig takes them
    (``ground_mm`` None frees the ground link: the scale-invariant objectives then have no
    isolated optimum). ``jobs`` and ``scheduler`` say where the cases run and change no record.
    """

    objectives: tuple[str, str] = field(default=("transmission", "compact"), metadata=cli(Option(
        "--objectives", f"minimise A with B held to each limit; two of {', '.join(ALL_OBJECTIVES)} (default: "
        "transmission compact)", metavar=("A", "B"), nargs=2, choices=ALL_OBJECTIVES)))
    points: int = field(default=11, metadata=cli(Option(
        "--points", f"K, the front's points with its two ends, 2..{MAX_FRONT_POINTS} (default: {{default}})",
        type=int)))
    ground_mm: float | None = field(default=280.0, metadata=cli(Option(
        "--ground-mm", "fixed ground link, mm, inside the box, or 'free' (default: {default:g}, the paper's)",
        metavar="MM|free", parse=length_or_free)))
    grid_points: int = field(default=360, metadata=cli(Option(
        "--grid-points", f"crank-grid points of the NLP, 8..{MAX_POINTS} (default: {{default}})", type=int)))
    target_range_deg: float = field(default=80.0, metadata=cli(Option(
        "--target-range-deg", "rocker swing, deg, in (0, 180] (default: {default:g})", type=finite_float)))
    lower_mm: float = field(default=100.0, metadata=cli(Option(
        "--bounds-mm", "link-length box, mm, 0 < LO < HI <= 2000 (default: 100 300)", metavar=("LO", "HI"),
        nargs=2, type=finite_float, fields=("lower_mm", "upper_mm"))))
    upper_mm: float = 300.0
    transmission_min_deg: float = field(default=30.0, metadata=cli(Option(
        "--transmission-deg", "transmission-angle limits, deg (default: 30 150)", metavar=("MIN", "MAX"), nargs=2,
        type=finite_float, fields=("transmission_min_deg", "transmission_max_deg"))))
    transmission_max_deg: float = 150.0
    # sqp-exchange: where B peaks between grid angles above its limit, the full-grid solvers'
    # own fall-backs (IPOPT from two starts) cannot help and the back-off does; measured on
    # transmission x smoothness, 21 points: 0.92 s against 3.96 s for sqp, the same front
    solver: Literal[NLP_SOLVERS] = field(default="sqp-exchange", metadata=cli(Option(
        "--solver", "the NLP solver (default: {default})", choices=NLP_SOLVERS)))
    starts: int = field(default=8, metadata=cli(Option(
        "--starts", f"generated starts of each objective's own optimum, 1..{MAX_STARTS} (default: {{default}})",
        type=int)))
    chains: int = field(default=2, metadata=cli(Option(
        "--chains", f"warm-started runs the sweep is cut into (cases of the engine), 1..{MAX_CHAINS} (default: "
        "{default}; the front depends on it, not on --jobs)", type=int)))
    seed: int = field(default=0, metadata=cli(Option(
        "--seed", "seed of the generated starts (default: {default})", type=int)))
    reference_mm: tuple[float, float, float, float] | None = field(default=PAPER_LENGTHS_MM, metadata=cli(Option(
        "--reference-mm", "a design to place against the front, four lengths in mm, or 'none' (default: the "
        f"paper's {' '.join(f'{v:g}' for v in PAPER_LENGTHS_MM)})", metavar="MM", nargs="+", parse=_reference)))
    design: Design = field(default_factory=Design)
    jobs: int | None = None  # None: the number of cores
    scheduler: str | None = None

    def __post_init__(self):
        o = type(self).__name__
        obj = self.objectives
        if (not isinstance(obj, tuple) or len(obj) != 2 or any(v not in ALL_OBJECTIVES for v in obj)
                or obj[0] == obj[1]):
            raise ValueError(f"{o}.objectives = {obj!r}: expected two different objectives from {ALL_OBJECTIVES}")
        _whole(o, "points", self.points, 2, MAX_FRONT_POINTS)
        _whole(o, "grid_points", self.grid_points, 8, MAX_POINTS)
        _whole(o, "starts", self.starts, 1, MAX_STARTS)
        _whole(o, "chains", self.chains, 1, MAX_CHAINS)
        _whole(o, "seed", self.seed, 0, MAX_SEED)
        if self.solver not in NLP_SOLVERS:
            raise ValueError(f"{o}.solver = {self.solver!r}: expected one of {NLP_SOLVERS}")
        if self.reference_mm is not None:
            ref = self.reference_mm
            if (not isinstance(ref, tuple) or len(ref) != 4
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in ref)):
                raise ValueError(f"{o}.reference_mm = {ref!r}: expected four link lengths in mm, or None")
            try:
                LinkLengths(*(v / 1000.0 for v in ref))  # finite, positive, at most 2 m
            except ValueError as exc:
                raise ValueError(f"{o}.reference_mm = {ref!r}: {exc}") from None
        if not isinstance(self.design, Design):
            raise ValueError(f"{o}.design = {self.design!r}: expected a Design")
        self.problem(obj[0])  # the box, the ground and the limits, checked by ProblemConfig
        self.executor  # validates jobs and scheduler

    @property
    def interior_points(self) -> int:
        return self.points - 2

    def problem(self, objective: str, limit_value: float | None = None) -> ProblemConfig:
        """The NLP: ``objective`` under the design constraints, with B <= ``limit_value``
        when one is given (B the second of :attr:`objectives`)."""
        limited = limit_value is not None
        return ProblemConfig(objective=objective, points=self.grid_points, lower_mm=self.lower_mm,
                             upper_mm=self.upper_mm, target_range_deg=self.target_range_deg,
                             transmission_min_deg=self.transmission_min_deg,
                             transmission_max_deg=self.transmission_max_deg, ground_mm=self.ground_mm,
                             limit_objective=self.objectives[1] if limited else None,
                             limit_value=float(limit_value) if limited else None)


def epsilon_grid(b_low: float, b_high: float, points: int) -> list[float]:
    """K values of B's limit spread evenly over [b_low, b_high], both included."""
    if points == 1 or b_high <= b_low:
        return [float(b_low)]
    return [float(b_low + (b_high - b_low) * k / (points - 1)) for k in range(points)]


def fine_objectives(lengths_mm, config: TradeoffConfig) -> dict:
    """Both objectives of a design on the 0.01 deg grid ({name: value}, NaN for a design that
    is not a crank-rocker), from the same check every result passes."""
    from solvers.verify import verify

    out = {}
    for name in config.objectives:
        check = verify(lengths_mm, config.problem(name), config.design)
        out[name] = check.fun if math.isfinite(check.fun) else math.nan
    return out


def result_fields(result, names) -> dict:
    """The named fields of a DesignResult, JSON-ready (without ``to_dict``'s deep copy of the
    multipliers and every row, which a front point does not keep)."""
    from solvers.json_data import jsonable

    return {n: jsonable(getattr(result, n)) for n in names}


def run_study(config: TradeoffConfig, out_dir, progress: bool = False) -> dict:
    """Both stages on ``config.executor`` (records in ``out_dir/records``), resuming:
    {"anchors": the anchor stage's Outcome, "chains": the chains' Outcome or None when an
    anchor is not verified (no front can be made), "ran", "reused"}."""
    from . import chains

    executor = config.executor
    anchors = engine.run("studies.tradeoff.anchors", config, out_dir, executor, progress=progress)
    plan = chains.chains_config(config, anchors.records)
    outcome = None
    if plan is not None:
        outcome = engine.run("studies.tradeoff.chains", plan, out_dir, executor, progress=progress)
    runs = [o for o in (anchors, outcome) if o is not None]
    return {"anchors": anchors, "chains": outcome, "ran": sum(o.ran for o in runs),
            "reused": sum(o.reused for o in runs)}
