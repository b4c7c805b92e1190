"""Thin functions over the three layers: what ``ankle-design`` does, callable from Python.

Every function here calls the code the command line runs (``studies.optimize.solve`` for
``optimize``, each study's ``run_study``/``write_outputs`` for the studies), so the API and
the CLI give the same numbers for the same inputs (tests/test_api.py checks this against the
CLI's JSON). Units as everywhere at the edges: lengths in mm, angles in degrees, forces in N,
torques in N m. Tables convert to a :class:`pandas.DataFrame` with ``to_frame()`` (pandas is
the optional extra ``frames``; everything else works without it).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Sequence

from formulation.cycle import CycleAnalysis
from formulation.cycle import analyze as _analyze
from formulation.design import Design, ExternalLoad, LinkLengths
from formulation.patient import LoadModel, Patient
from formulation.problem import ProblemConfig
from solvers.result import DesignResult
from studies.compare import CompareConfig
from studies.config import ReproduceConfig
from studies.robustness import RobustnessConfig, Variant
from studies.tolerance import ToleranceConfig

Problem = ProblemConfig  # the design problem: objective, grid, bounds, target swing, limits
SolverName = Literal["ipopt", "sqp", "ipopt-exchange", "sqp-exchange", "de"]

__all__ = ["CompareConfig", "CycleAnalysis", "Design", "DesignResult", "ExternalLoad", "LinkLengths",
           "LoadModel", "Patient", "PatientsConfig", "Problem", "ProblemConfig", "ReproduceConfig",
           "RobustnessConfig", "StudyResult", "SweepResult", "ToleranceConfig", "Variant", "analyze", "compare",
           "cycle_frame", "frame", "patients", "read_cohort", "reproduce", "robustness", "solve", "sweep", "tolerance"]


def _pandas():
    try:
        import pandas
    except ImportError:  # pragma: no cover - the frames extra is in the test extra
        raise ImportError("to_frame() needs pandas: pip install 'ankle-rehab-design[frames]'") from None
    return pandas


def frame(rows: Sequence[dict]):
    """A :class:`pandas.DataFrame` of ``rows`` (dicts; a result's ``to_dict()`` works).

    >>> float(frame([{"a_mm": 1.0}, {"a_mm": 2.0}])["a_mm"].sum())
    3.0
    """
    return _pandas().DataFrame([dict(r) for r in rows])


# --- one design --------------------------------------------------------------------------------

def analyze(design: Design | None = None, points: int = 360) -> CycleAnalysis:
    """One design over ``points`` crank angles (``ankle-design analyze``).

    Parameters
    ----------
    design : Design, optional
        The device: link lengths (stored in m, ``LinkLengths.from_mm`` at the edge), tube
        section, material, external load F_E (N) at arm r_E (m). Default: the paper's
        280/104/235/164 mm under the 150 kg subject's leg weight.
    points : int
        Crank angles over one turn, 4..360 000.

    Returns
    -------
    CycleAnalysis
        Angles in degrees (``theta4_deg``, ``gamma_deg``, ...), the input torque in N m,
        stresses in Pa; ``summary()`` is the CLI's JSON object, ``plot(ax)`` draws theta4.

    Examples
    --------
    The paper's design swings its rocker about 80 deg (the paper's design target):

    >>> a = analyze(points=72)
    >>> abs(a.rocker_range_deg - 80.0) < 1.0
    True
    >>> len(a.theta2_deg)
    72
    """
    return _analyze(design or Design(), points=points)


def cycle_frame(analysis: CycleAnalysis):
    """The crank cycle of an analysis as a DataFrame, one row per crank angle (degrees, N m).

    >>> df = cycle_frame(analyze(points=8))
    >>> list(df.columns)[:2], len(df)
    (['theta2_deg', 'theta3_deg'], 8)
    """
    a = analysis
    return _pandas().DataFrame({"theta2_deg": a.theta2_deg, "theta3_deg": a.theta3_deg,
                                "theta4_deg": a.theta4_deg, "gamma_deg": a.gamma_deg,
                                "input_torque_nm": a.input_torque_nm})


def solve(problem: ProblemConfig | None = None, solver: SolverName = "ipopt", starts: int = 8, seed: int = 0,
          design: Design | None = None, paper_reading: Literal["printed", "intended"] | None = None
          ) -> DesignResult:
    """An optimal design (``ankle-design optimize``): the same code, the same result.

    Parameters
    ----------
    problem : ProblemConfig (alias ``Problem``), optional
        Objective (``paper`` deg, ``transmission`` deg, ``torque`` N m, ``compact`` mm), crank
        grid, length box (mm), target swing (deg), transmission limits (deg), fixed ground (mm).
    solver : {"ipopt", "sqp", "ipopt-exchange", "sqp-exchange", "de"}
        The full-grid NLP by IPOPT or by SQP (the fast path, IPOPT behind it), the same
        problem by constraint exchange (either inner solver), or differential evolution.
    starts : int
        IPOPT: generated starts (1..100); the best verified result is returned. DE ignores it.
    seed : int
        Seed of the start generator / DE, 0..2**32 - 1.
    design : Design, optional
        Section, material and load (N, m); its link lengths are not used.
    paper_reading : {"printed", "intended"}, optional
        With ``solver="de"`` and objective ``paper``: the paper's pseudo-objective.

    Returns
    -------
    DesignResult
        ``x`` the lengths r1..r4 in mm, ``fun`` the objective in its unit, ``success``
        (converged *and* verified on the 0.01 deg grid), ``to_dict()`` the CLI's JSON.

    Examples
    --------
    >>> r = solve(Problem(objective="compact", points=24, target_range_deg=70.0), starts=2)
    >>> r.success, round(r.rocker_range_deg, 6)
    (True, 70.0)
    >>> abs(r.fun - sum(r.x)) < 1e-6  # compact: the sum of the lengths, mm
    True
    """
    from studies.optimize import OptimizeConfig, solve as _solve

    config = OptimizeConfig(solver=solver, seed=seed, starts=starts, paper_reading=paper_reading,
                            problem=problem or ProblemConfig(), design=design or Design())
    return _solve(config)


# --- a sweep of one built NLP ------------------------------------------------------------------

@dataclass(frozen=True)
class SweepResult:
    """One :class:`DesignResult` per value of ``parameter`` (a field of ProblemConfig, in its
    own unit, e.g. ``target_range_deg``); ``builds`` NLPs were built for the whole sweep."""

    parameter: str
    values: tuple
    results: tuple
    warm_start: bool
    builds: int = 1

    def to_frame(self):
        """One row per value: the value, success, objective, lengths r1..r4 (mm), swing (deg),
        iterations, wall time (s)."""
        rows = []
        for v, r in zip(self.values, self.results):
            rows.append({self.parameter: v, "success": r.success, "fun": r.fun,
                         **{f"r{i + 1}_mm": x for i, x in enumerate(r.x)},
                         "rocker_range_deg": r.rocker_range_deg,
                         "transmission_min_deg": r.transmission_angle_extremes_deg[0],
                         "transmission_max_deg": r.transmission_angle_extremes_deg[1],
                         "max_violation": r.max_violation, "nit": r.nit, "wall_time_s": r.wall_time_s,
                         "warm_started": bool(r.extra.get("warm_started", False))})
        return frame(rows)


def sweep(problem: ProblemConfig, parameter: str, values: Sequence[float], warm_start: bool = True,
          design: Design | None = None, starts: int = 4, seed: int = 0) -> SweepResult:
    """Re-solve one built IPOPT NLP along ``parameter`` (build once, solve many).

    Parameters
    ----------
    problem : ProblemConfig
        The base problem; ``parameter`` takes each of ``values`` in turn.
    parameter : str
        A field of ProblemConfig that the NLP takes as a parameter or bound, not one that
        changes its structure: ``target_range_deg``, ``transmission_min_deg`` /
        ``transmission_max_deg`` (deg), ``lower_mm`` / ``upper_mm`` / ``ground_mm`` /
        ``rocker_min_mm`` (mm), ``singularity_min``, ``grashof_margin_mm`` (mm).
    values : sequence of float
        The parameter's values, in its unit.
    warm_start : bool
        True: the first value from ``starts`` generated starts, each next one warm-started
        from the previous value's result (its design and multipliers); a warm solve that
        does not end verified falls back to the generated starts. False: every value from
        the generated starts (cold).
    design : Design, optional
        Section, material and load.
    starts, seed : int
        Generated starts of a cold solve and their seed.

    Examples
    --------
    >>> s = sweep(Problem(objective="compact", points=24), "target_range_deg", [60.0, 70.0])
    >>> [round(r.rocker_range_deg, 6) for r in s.results], s.builds
    ([60.0, 70.0], 1)
    """
    from solvers.ipopt import IpoptDesignSolver
    from solvers.multistart import best_of_starts

    names = {f.name for f in dataclasses.fields(ProblemConfig)}
    if parameter not in names:
        raise ValueError(f"sweep parameter = {parameter!r}: expected a field of ProblemConfig "
                         f"({', '.join(sorted(names))})")
    configs = [dataclasses.replace(problem, **{parameter: v}) for v in values]
    if not configs:
        raise ValueError("sweep values: expected at least one value")
    if any(c.structure_key() != problem.structure_key() for c in configs):
        raise ValueError(f"sweep parameter = {parameter!r}: changes the NLP's structure (objective, points, "
                         "singularity measure, a fixed ground or not); sweep a parameter or bound instead")
    design = design or Design()
    before = IpoptDesignSolver.builds
    solver = IpoptDesignSolver(problem, prepare_warm_start=warm_start)
    results, previous = [], None
    for config in configs:
        res = None
        if warm_start and previous is not None and previous.success:
            res = solver.solve(previous.x, config=config, design=design, seed=seed, warm_start=previous)
        if res is None or not res.success:
            res = best_of_starts(solver, config, design, seed=seed, n_starts=starts)
        results.append(res)
        previous = res
    return SweepResult(parameter, tuple(values), tuple(results), warm_start, IpoptDesignSolver.builds - before)


# --- the studies -------------------------------------------------------------------------------

@dataclass(frozen=True)
class StudyResult:
    """What a study returned: its ``summary`` (the ``summary.json`` or JSON object the command
    writes), the folder it wrote (``out_dir``), and ``table``, the CSV whose rows
    :meth:`to_frame` returns (one row per case, patient or tolerance class)."""

    study: str
    summary: dict
    out_dir: Path | None
    table: Path | None = None
    rows: tuple = field(default=(), repr=False)

    def to_frame(self):
        if self.table is not None:
            return _pandas().read_csv(self.table)
        return frame(self.rows)


def _out(out_dir) -> Path:
    from studies.validate import prepare_out_dir

    return prepare_out_dir(out_dir, "out_dir")


def compare(config: CompareConfig, out_dir) -> StudyResult:
    """IPOPT against differential evolution over seeds (``ankle-design compare``).

    Writes ``records/``, ``cases.csv``, ``nlp_vs_de.tex``, figures and ``summary.json`` into
    ``out_dir`` (resuming finished cases); objectives in their units (deg, N m, mm), wall
    times in s. ``to_frame()``: one row per case (``cases.csv``).

    Examples
    --------
    >>> import tempfile
    >>> c = CompareConfig(seeds=(0,), objectives=("compact",), points=24, ipopt_starts=2, de_maxiter=30,
    ...                   paper_readings=False, band_reference=False, exchange=False, jobs=1)
    >>> s = compare(c, tempfile.mkdtemp())
    >>> sorted(s.to_frame()["solver"])
    ['de', 'ipopt']
    """
    from studies.compare import outputs, run_study

    out = _out(out_dir)
    outcome = run_study(config, out)
    summary = outputs.write_outputs(outcome.records, config, out)
    return StudyResult("compare", summary, out, out / "cases.csv")


def robustness(config: RobustnessConfig, out_dir) -> StudyResult:
    """How reliably each solver reaches a verified optimum from K starts, per problem variant
    (``ankle-design robustness``); variants give the swing (deg), transmission limits (deg),
    length box and ground (mm). ``to_frame()``: one row per case (``cases.csv``).

    Examples
    --------
    >>> import tempfile
    >>> c = RobustnessConfig(objectives=("compact",), solvers=("ipopt",), starts=2,
    ...                      variants=(Variant(points=24),), jobs=1)
    >>> s = robustness(c, tempfile.mkdtemp())
    >>> len(s.to_frame()), s.summary["rows"][0]["starts"]
    (2, 2)
    """
    from studies import robustness as study

    out = _out(out_dir)
    t0 = time.perf_counter()
    outcome = study.run_study(config, out)
    summary = study.write_outputs(outcome.records, config, out, wall_time_s=time.perf_counter() - t0)
    return StudyResult("robustness", summary, out, out / "cases.csv")


def tolerance(config: ToleranceConfig, out_dir=None) -> StudyResult:
    """Sensitivities (deg/mm), tolerance budget (mm), Monte Carlo of the swing (deg) and the
    prototype's as-built lengths (``ankle-design tolerance``). With ``out_dir``: also
    ``tolerance.json``, ``samples.csv`` and the histogram. ``to_frame()``: one row per
    tolerance class.

    Examples
    --------
    >>> s = tolerance(ToleranceConfig(samples=200, classes_mm=(0.5, 2.0)))
    >>> list(s.to_frame()["tolerance_mm"])
    [0.5, 2.0]
    """
    from studies import tolerance as study

    out = _out(out_dir) if out_dir is not None else None
    result = study.run_study(config, keep_samples=out is not None)
    if out is not None:
        study.write_outputs(result, out)
    public = {k: v for k, v in result.items() if not k.startswith("_")}
    return StudyResult("tolerance", public, out, None, tuple(public["classes"]))


@dataclass(frozen=True)
class PatientsConfig:
    """A patient cohort for ``patients``: the options of ``ankle-design patients --cohort``.

    ``patients`` is a tuple of ``(id, Patient)`` (see :func:`read_cohort` for a CSV file);
    ``lengths_mm`` the device (mm, a crank-rocker); ``redesign`` also designs a device per
    patient by SQP, IPOPT behind it (objective ``torque``) with target swing = ROM x ``safety_fraction``,
    lengths in ``bounds_mm`` and ``points`` crank angles.
    """

    patients: tuple = ()
    lengths_mm: tuple = (280.0, 104.0, 235.0, 164.0)
    model: LoadModel = field(default_factory=LoadModel)
    mounting: str = "window_centre"
    redesign: bool = False
    safety_fraction: float = 0.9
    bounds_mm: tuple = (50.0, 300.0)
    points: int = 360

    def __post_init__(self):
        if not self.patients or any(not (isinstance(p, tuple) and len(p) == 2 and isinstance(p[1], Patient))
                                    for p in self.patients):
            raise ValueError(f"PatientsConfig.patients = {self.patients!r}: expected a non-empty tuple of "
                             "(id, Patient)")
        from formulation.patient import MOUNTINGS

        if self.mounting not in MOUNTINGS:
            raise ValueError(f"PatientsConfig.mounting = {self.mounting!r}: expected one of {MOUNTINGS}")
        if not (isinstance(self.safety_fraction, (int, float)) and 0 < self.safety_fraction <= 1):
            raise ValueError(f"PatientsConfig.safety_fraction = {self.safety_fraction!r}: expected a number in (0, 1]")
        ProblemConfig(objective="torque", points=self.points, lower_mm=self.bounds_mm[0], upper_mm=self.bounds_mm[1])
        self.design()  # a crank-rocker

    def design(self) -> Design:
        from formulation.grashof import require_crank_rocker

        return Design(lengths=require_crank_rocker(LinkLengths.from_mm(*self.lengths_mm)))

    def study_config(self):
        """The cohort study these options run (in this process)."""
        from studies.patients.cohort import CohortStudyConfig

        return CohortStudyConfig(patients=self.patients, design_mm=tuple(self.lengths_mm), model=self.model,
                                 mounting=self.mounting, redesign=self.redesign,
                                 safety_fraction=self.safety_fraction, points=self.points,
                                 bounds_mm=tuple(self.bounds_mm), jobs=1)


def read_cohort(path) -> tuple:
    """The ``(id, Patient)`` rows of a cohort CSV file (columns id, sex, height_m (m), mass_kg
    (kg), optional plantar_deg, dorsi_deg (deg), strength_fraction), as ``ankle-design
    patients --cohort`` reads it.

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.csv"
    >>> _ = p.write_text("id,sex,height_m,mass_kg\\nA,female,1.6,60\\n")
    >>> [(pid, pt.height_m) for pid, pt in read_cohort(p)]
    [('A', 1.6)]
    """
    from studies.patients import read_cohort as _read

    return tuple(_read(path, "path"))


def patients(config: PatientsConfig, out_dir) -> StudyResult:
    """The device checked for each patient (hand torque N m against the available arm torque,
    factor of safety per link, swing in the patient's window, deg) and, with ``redesign``, the
    device each patient needs (``ankle-design patients --cohort``). Writes ``patients.csv``,
    ``patients.tex`` and ``patients.json``; ``to_frame()``: one row per patient.

    Examples
    --------
    >>> import tempfile
    >>> c = PatientsConfig(patients=(("tall", Patient(height_m=1.9, mass_kg=90.0, sex="male")),))
    >>> s = patients(c, tempfile.mkdtemp())
    >>> df = s.to_frame()
    >>> list(df["id"]), bool(df["hand_torque_nm"][0] > 0)
    (['tall'], True)
    """
    from studies.patients import cohort as patient_cohort, rows as patient_rows

    out = _out(out_dir)
    design = config.design()
    cohort = patient_cohort.run(config.study_config(), out)
    caption = patient_rows.COHORT_CAPTION.format(device=patient_rows.device_text(design), fos=design.safety_factor)
    patient_cohort.write_outputs(cohort, "patients", caption, config.redesign)
    public = list(cohort.rows())
    return StudyResult("patients", {"patients": public}, out, out / "patients.csv")


def reproduce(config: ReproduceConfig, out_dir, only: Sequence[str] | None = None) -> StudyResult:
    """Recompute the paper's results (``ankle-design reproduce``): tables, figures, a report,
    into ``out_dir`` (``config.out_dir`` is replaced); ``only`` keeps the named sections.
    ``to_frame()``: one row per section (name, status, wall time in s).

    Examples
    --------
    >>> import tempfile
    >>> s = reproduce(ReproduceConfig(quick=True, compile_pdf=False), tempfile.mkdtemp(), only=["kinematics"])
    >>> list(s.to_frame()["section"])
    ['kinematics']
    """
    from studies.reproduce import reproduce as _reproduce

    out = _out(out_dir)
    summary = _reproduce(dataclasses.replace(config, out_dir=str(out)), only=only, progress=False)
    rows = tuple({"section": name, **{k: v for k, v in sec.items() if not isinstance(v, (dict, list))}}
                 for name, sec in summary["sections"].items())
    return StudyResult("reproduce", summary, out, None, rows)
