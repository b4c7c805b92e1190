"""The options of a patient cohort for :func:`ankle_design.patients` (``ankle-design patients
--cohort``) and the reading of a cohort CSV file. Lengths in mm, heights in m, masses in kg."""
from __future__ import annotations

from dataclasses import dataclass, field

from formulation.design import Design, LinkLengths
from formulation.patient import LoadModel, Patient
from formulation.problem import ProblemConfig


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
