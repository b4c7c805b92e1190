"""Validated, frozen design data: link lengths, tube section, material, load and drive.

SI units inside (m, N, Pa, rad); the unit is in every field name. The defaults are the
paper's (section 4 and 6): 1/2" x 1" x 2 mm aluminium rectangular tube, 276 MPa, safety
factor 1.5, chain drive 11:33 teeth, subject 1.80 m / 150 kg.

The paper gives neither the external load F_E nor its point r_E on the rocker. Figure 5
calls F_E "the subject's leg weight", so the default magnitude is the foot + shank mass
fraction of the 150 kg subject (0.0145 + 0.0465 = 0.061 of body mass, Winter,
*Biomechanics and Motor Control of Human Movement*, 4th ed., Table 4.1) times g, acting
vertically downward; the default arm is half the paper's rocker (82 mm). Which loads
reproduce the paper's 3.82 N·m is a study, see docs/MODEL.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

STANDARD_GRAVITY_M_S2 = 9.80665
INCH_M = 0.0254
# Winter (2009), Table 4.1: segment mass / body mass for the foot and the leg (shank).
FOOT_MASS_FRACTION = 0.0145
SHANK_MASS_FRACTION = 0.0465


class DesignError(ValueError):
    """A design value is out of its valid range; the message names the field."""


def _check_positive(owner: str, name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise DesignError(f"{owner}.{name} = {value!r}: expected a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise DesignError(f"{owner}.{name} = {value!r}: must be finite")
    if value <= 0:
        raise DesignError(f"{owner}.{name} = {value!r}: must be > 0")


def _check_all_positive(obj, skip=()) -> None:
    for f in fields(obj):
        if f.name not in skip:
            _check_positive(type(obj).__name__, f.name, getattr(obj, f.name))


@dataclass(frozen=True)
class LinkLengths:
    """The four link lengths of the crank-rocker (paper's r1..r4), metres."""

    ground_m: float
    crank_m: float
    coupler_m: float
    rocker_m: float

    def __post_init__(self):
        _check_all_positive(self)

    @classmethod
    def from_mm(cls, ground, crank, coupler, rocker) -> "LinkLengths":
        values = [ground, crank, coupler, rocker]
        for name, v in zip(("ground", "crank", "coupler", "rocker"), values):
            _check_positive("LinkLengths", f"{name}_mm", v)
        return cls(*(float(v) / 1000.0 for v in values))

    @classmethod
    def paper(cls) -> "LinkLengths":
        """The paper's design, section 4: r1 = 280, r2 = 104, r3 = 235, r4 = 164 mm."""
        return cls.from_mm(280.0, 104.0, 235.0, 164.0)

    def as_array(self) -> np.ndarray:
        """[r1, r2, r3, r4] in metres."""
        return np.array([self.ground_m, self.crank_m, self.coupler_m, self.rocker_m])

    def as_mm(self) -> list[float]:
        return [1000.0 * v for v in self.as_array()]


@dataclass(frozen=True)
class TubeSection:
    """Rectangular hollow tube. Bending is in the mechanism's plane, about the axis across
    the width, so ``height_m`` is the in-plane depth (the paper's d_i)."""

    width_m: float = 0.5 * INCH_M
    height_m: float = 1.0 * INCH_M
    wall_m: float = 0.002

    def __post_init__(self):
        _check_all_positive(self)
        limit = 0.5 * min(self.width_m, self.height_m)
        if self.wall_m >= limit:
            raise DesignError(
                f"TubeSection.wall_m = {self.wall_m!r}: must be < half the smaller outer "
                f"dimension ({limit!r} m), otherwise the tube has no hole"
            )

    @property
    def area_m2(self) -> float:
        return tube_area(self.width_m, self.height_m, self.wall_m)

    @property
    def second_moment_m4(self) -> float:
        return tube_second_moment(self.width_m, self.height_m, self.wall_m)

    @property
    def extreme_fibre_m(self) -> float:
        """Distance from the neutral axis to the outer fibre (d_i / 2)."""
        return 0.5 * self.height_m


def tube_area(width, height, wall):
    """Cross-section area of a rectangular tube, m² (works on CasADi symbols too)."""
    return width * height - (width - 2 * wall) * (height - 2 * wall)


def tube_second_moment(width, height, wall):
    """Second moment of area about the axis parallel to the width, m⁴."""
    return (width * height**3 - (width - 2 * wall) * (height - 2 * wall) ** 3) / 12.0


@dataclass(frozen=True)
class Material:
    """Link material; the paper's aluminium alloy with 276 MPa strength [its ref. 32]."""

    name: str = "aluminium 6061-T6"
    strength_pa: float = 276e6
    density_kg_m3: float = 2700.0

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise DesignError(f"Material.name = {self.name!r}: expected a non-empty string")
        _check_all_positive(self, skip=("name",))


@dataclass(frozen=True)
class Subject:
    """The subject the device is sized for (paper: 1.80 m, 150 kg)."""

    height_m: float = 1.80
    mass_kg: float = 150.0

    def __post_init__(self):
        _check_all_positive(self)

    @property
    def leg_weight_n(self) -> float:
        """Foot + shank weight, N (Winter's segment mass fractions)."""
        return (FOOT_MASS_FRACTION + SHANK_MASS_FRACTION) * self.mass_kg * STANDARD_GRAVITY_M_S2


@dataclass(frozen=True)
class ExternalLoad:
    """The load F_E on the rocker: magnitude, direction in the ground frame O2X2Y2
    (degrees from +X, so -90 is straight down: a weight) and arm r_E from the rocker pivot
    O4 along the rocker."""

    force_n: float = field(default_factory=lambda: Subject().leg_weight_n)
    direction_deg: float = -90.0
    arm_m: float = 0.082

    def __post_init__(self):
        _check_positive("ExternalLoad", "force_n", self.force_n)
        _check_positive("ExternalLoad", "arm_m", self.arm_m)
        d = self.direction_deg
        if isinstance(d, bool) or not isinstance(d, (int, float, np.integer, np.floating)) or not math.isfinite(d):
            raise DesignError(f"ExternalLoad.direction_deg = {d!r}: expected a finite number of degrees")

    @property
    def components_n(self) -> tuple[float, float]:
        a = math.radians(self.direction_deg)
        return self.force_n * math.cos(a), self.force_n * math.sin(a)


@dataclass(frozen=True)
class ChainDrive:
    """Chain drive from the hand crank to the mechanism's crank r2 (paper: 11 and 33 teeth).

    The paper uses it "to decrease the necessary torque": the hand turns the 11-tooth
    sprocket, the crank carries the 33-tooth one, so the hand torque is T * 11/33.
    """

    hand_teeth: int = 11
    crank_teeth: int = 33

    def __post_init__(self):
        for name in ("hand_teeth", "crank_teeth"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise DesignError(f"ChainDrive.{name} = {v!r}: expected a whole number of teeth >= 1")

    @property
    def ratio(self) -> float:
        """Crank turns per hand turn's inverse: hand torque = crank torque * ratio."""
        return self.hand_teeth / self.crank_teeth


@dataclass(frozen=True)
class Design:
    """Everything the model needs for one device."""

    lengths: LinkLengths = field(default_factory=LinkLengths.paper)
    section: TubeSection = field(default_factory=TubeSection)
    material: Material = field(default_factory=Material)
    safety_factor: float = 1.5
    load: ExternalLoad = field(default_factory=ExternalLoad)
    drive: ChainDrive = field(default_factory=ChainDrive)

    def __post_init__(self):
        for name, kind in (("lengths", LinkLengths), ("section", TubeSection), ("material", Material),
                           ("load", ExternalLoad), ("drive", ChainDrive)):
            if not isinstance(getattr(self, name), kind):
                raise DesignError(f"Design.{name} = {getattr(self, name)!r}: expected a {kind.__name__}")
        _check_positive("Design", "safety_factor", self.safety_factor)

    @property
    def allowable_stress_pa(self) -> float:
        return self.material.strength_pa / self.safety_factor
