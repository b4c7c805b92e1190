"""Thin functions over the three layers: what ``ankle-design`` does, callable from Python.

Every function of the API calls the code the command line runs (``studies.optimize.solve`` for
``optimize``, each study's ``run_study``/``write_outputs`` for the studies), so the API and
the CLI give the same numbers for the same inputs (tests/project/test_api.py checks this against the
CLI's JSON). Units as everywhere at the edges: lengths in mm, angles in degrees, forces in N,
torques in N m. Tables convert to a :class:`pandas.DataFrame` with ``to_frame()`` (pandas is
the optional extra ``frames``; everything else works without it).

This module is the API's namespace; beside it: one design's optimization and sweep
(:mod:`ankle_design.optimization`), the patient cohort's options (:mod:`ankle_design.cohort`)
and the tables (:mod:`ankle_design.frames`).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from formulation.cycle import CycleAnalysis
from formulation.cycle import analyze as _analyze
from formulation.design import Design, ExternalLoad, LinkLengths
from formulation.patient import LoadModel, Patient
from formulation.problem import ProblemConfig
from solvers.result import DesignResult
from studies.classical import ClassicalConfig
from studies.compare import CompareConfig
from studies.config import ReproduceConfig
from studies.robustness import RobustnessConfig, Variant
from studies.tolerance import ToleranceConfig

from .cohort import PatientsConfig, read_cohort
from .frames import frame, require_pandas
from .optimization import Problem, SweepResult, solve, sweep

__all__ = ["ClassicalConfig", "CompareConfig", "CycleAnalysis", "Design", "DesignResult", "ExternalLoad", "LinkLengths",
           "LoadModel", "Patient", "PatientsConfig", "Problem", "ProblemConfig", "ReproduceConfig",
           "RobustnessConfig", "StudyResult", "SweepResult", "ToleranceConfig", "Variant", "analyze", "classical",
           "compare",
           "cycle_frame", "frame", "patients", "read_cohort", "reproduce", "robustness", "solve", "sweep", "tolerance"]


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
    return require_pandas().DataFrame({"theta2_deg": a.theta2_deg, "theta3_deg": a.theta3_deg,
                                "theta4_deg": a.theta4_deg, "gamma_deg": a.gamma_deg,
                                "input_torque_nm": a.input_torque_nm})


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
            return require_pandas().read_csv(self.table)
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
    from studies.compare.summary import aggregate

    out = _out(out_dir)
    outcome = run_study(config, out)
    summary = outputs.write_outputs(aggregate(outcome.records, config), config, out, records=outcome.records)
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
    from studies.robustness.outputs import write_outputs
    from studies.robustness.summary import aggregate

    out = _out(out_dir)
    t0 = time.perf_counter()
    outcome = study.run_study(config, out)
    wall = time.perf_counter() - t0
    summary = write_outputs(aggregate(outcome.records, config), config, out, records=outcome.records, wall_time_s=wall)
    return StudyResult("robustness", summary, out, out / "cases.csv")


def classical(config: ClassicalConfig, out_dir) -> StudyResult:
    """The classical crank-rocker problem (``ankle-design classical``): the least worst
    transmission-angle deviation (deg) over rocker swings (deg) x time ratios, each family
    of slow stroke apart. Writes ``records/``, ``classical.tex``, ``cases.csv``, the chart and
    ``summary.json`` into ``out_dir`` (resuming finished cases). ``to_frame()``: one row per
    cell (``cases.csv``).

    Examples
    --------
    >>> import tempfile
    >>> s = classical(ClassicalConfig(swings_deg=(60.0,), time_ratios=(1.0, 1.3), jobs=1), tempfile.mkdtemp())
    >>> [(c["stroke"], round(c["deviation_deg"], 2)) for c in s.summary["cells"]]
    [('neither', 30.0), ('with-crank', 53.96), ('against-crank', 68.51)]
    """
    from studies.classical import outputs, run_study

    out = _out(out_dir)
    outcome = run_study(config, out)
    summary = outputs.write_outputs(outputs.aggregate(outcome.records, config), config, out)
    return StudyResult("classical", summary, out, out / "cases.csv")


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
    from studies.tolerance.outputs import write_outputs

    out = _out(out_dir) if out_dir is not None else None
    result = study.run(config, out)
    if out is not None:
        write_outputs(result, config, out)
    return StudyResult("tolerance", result, out, None, tuple(result["classes"]))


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
    from studies.paper.job import reproduce as _reproduce

    out = _out(out_dir)
    summary = _reproduce(dataclasses.replace(config, out_dir=str(out)), only=only, progress=False)
    rows = tuple({"section": name, **{k: v for k, v in sec.items() if not isinstance(v, (dict, list))}}
                 for name, sec in summary["sections"].items())
    return StudyResult("reproduce", summary, out, None, rows)
