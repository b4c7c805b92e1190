"""`ankle-design build`: from an optimum to a device a workshop can assemble.

For one device (four link lengths, or a cohort or accommodation device with one crank hole
per swing setting) the build

* rounds the lengths to what a workshop measures (0.1 mm) and checks the rounded device: a
  crank-rocker, its transmission angle inside the design limits, its swing within the
  tolerance of the design's (:mod:`.parts`);
* sizes the section, the clevis pins at A and B, the shafts at O2, O4 and the handle with
  their ball bearings, the dowels, the chain and the frame by their governing modes, each a
  row of the utilisation table (:mod:`.sizing`), with standard parts at their standard sizes
  (:mod:`.standards`);
* chooses the layer stack so that every pair of solids, moving and fixed, keeps the running
  clearance over the whole cycle, or refuses with the first colliding pair
  (:mod:`.layout`, :mod:`.clearance`, :mod:`.stack`);
* writes the pack: a drawing of every made part (DXF and the PDF's sheets), the bill of
  materials with the standard designations, summary.json with the utilisation table, and
  with the ``cad`` extra the STEP of every solid and STLs of the made parts
  (:mod:`.outputs`).

docs/BUILD.md states every rule with the paper device's numbers.

Why this is not a study on :mod:`studies.engine`: a build is one deterministic pure function
of its config that takes a few seconds, and every check that decides whether the device may
be built must pass *before* anything is written. There is nothing to resume or to spread
over workers, and the engine's records would be written before the build knows it may
write. The pack is written into a temporary sibling directory and renamed into place
(:mod:`.outputs`), so it is whole or absent.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from formulation.design import MAX_LINK_LENGTH_M, MAX_LOAD_ARM_M, MAX_LOAD_FORCE_N, MAX_TUBE_M, ExternalLoad

from ..command import Option, cli
from ..design_options import LOAD_HELP
from ..validate import finite_float

MAX_SETTINGS = 6
MAX_ALLOWED_SWING_DEG = 10.0
MAX_CHAIN_CENTRE_MM = 2000.0
MIN_CHAIN_CENTRE_MM = 120.0  # the two sprockets' tips (70.8 + 26.5 mm) with room for the idler
MIN_CLEARANCE_POINTS, MAX_CLEARANCE_POINTS = 360, 7200
MIN_HANDLE_ARM_MM, MAX_HANDLE_ARM_MM = 50.0, 300.0
#: the optimiser's default transmission-angle limits (formulation.problem.ProblemConfig)
DEFAULT_TRANSMISSION_DEG = (30.0, 150.0)


class BuildRefused(ValueError):
    """The device cannot be built as asked (not a crank-rocker, a section or a joint that
    fails its stress check, holes that overlap, links that collide); one line naming why."""


def _number(owner, name, value, lo, hi, unit, lo_open=True):
    ok = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
          and (value > lo if lo_open else value >= lo) and value <= hi)
    if not ok:
        raise ValueError(f"{owner}.{name} = {value!r}: expected a finite number in "
                         f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}")


@dataclass(frozen=True)
class BuildConfig:
    """What to build; mm and degrees (the edges' units), validated on construction.

    ``crank_mm`` holds one crank length per setting (one for a plain design; a cohort or
    accommodation device up to ``MAX_SETTINGS``, distinct); ``setting_labels`` names them
    (e.g. the target swing). ``tube_mm`` (width, height, wall) is the section to build with;
    None takes the lightest catalogue tube of the stress sizing
    (:func:`solvers.tube_sizing.size_tube`). ``layers`` is the plane of ground (the frame,
    0), crank, coupler, rocker; None lets the tool choose (:mod:`.layout`). ``crank_deg`` is
    the crank angle of the STEP and the assembly sheet. ``transmission_deg`` are the design
    limits of the transmission angle the rounded device must keep, unless
    ``allow_poor_transmission``. The handle's shaft sits ``chain_centre_mm`` from O2 in the
    direction ``handle_deg``; its arm is ``handle_arm_mm`` long. The fields' metadata are
    options of ``ankle-design build`` (:mod:`studies.build.cli`: the device's own options).
    """

    ground_mm: float = 280.0
    crank_mm: tuple = (104.0,)
    coupler_mm: float = 235.0
    rocker_mm: float = 164.0
    setting_labels: tuple = ()
    # after the device's options (a cohort device's file may carry its load): --load given wins
    load_n: float = field(default=ExternalLoad().force_n, metadata=cli(Option(
        "--load", LOAD_HELP[0], metavar="N", type=finite_float)))
    load_arm_mm: float = field(default=82.0, metadata=cli(Option(
        "--load-arm", LOAD_HELP[1], metavar="MM", type=finite_float)))
    load_direction_deg: float = field(default=-90.0, metadata=cli(Option(
        "--load-direction", LOAD_HELP[2], metavar="DEG", type=finite_float)))
    tube_mm: tuple | None = field(default=None, metadata=cli(Option(
        "--tube", "tube width (across the plane), height (in-plane depth) and wall, mm (default: the lightest "
        "catalogue tube that passes the stress check)", metavar=("W", "H", "T"), nargs=3, type=finite_float)))
    allowed_swing_deg: float = field(default=1.0, metadata=cli(Option(
        "--allowed-deg", f"swing tolerance the hole spacing must hold, +-DEG, in (0, {MAX_ALLOWED_SWING_DEG:g}] "
        "(default: {default})", metavar="DEG", type=finite_float)))
    crank_deg: float = field(default=0.0, metadata=cli(Option(
        "--crank-deg", "crank angle of the assembly model and sheet, deg, in [-360, 360] (default: {default})",
        metavar="DEG", type=finite_float)))
    chain_centre_mm: float = field(default=300.0, metadata=cli(Option(
        "--chain-centre-mm", f"the handle's shaft from O2, mm, in [{MIN_CHAIN_CENTRE_MM:g}, {MAX_CHAIN_CENTRE_MM:g}] "
        "(default: {default})", metavar="MM", type=finite_float)))
    clearance_points: int = field(default=1080, metadata=cli(Option(
        "--points", f"crank angles of the clearance check, {MIN_CLEARANCE_POINTS}..{MAX_CLEARANCE_POINTS}, plus the "
        "dead centres (default: {default}: the handle turns 3 times as fast)", metavar="N", type=int)))
    layers: tuple | None = field(default=None, metadata=cli(Option(
        "--layers", "plane of ground (the frame, 0), crank, coupler, rocker (1..7); joined links in different "
        "planes (default: chosen so that everything clears)", metavar=("G", "C", "K", "R"), nargs=4, type=int)))
    source: str = "design"
    transmission_deg: tuple = field(default=DEFAULT_TRANSMISSION_DEG, metadata=cli(Option(
        "--transmission-deg", "transmission-angle limits the device must keep, deg, MIN in [0, 90], MAX in [90, "
        f"180] (default: {DEFAULT_TRANSMISSION_DEG[0]:g} {DEFAULT_TRANSMISSION_DEG[1]:g}, the optimiser's)",
        metavar=("MIN", "MAX"), nargs=2, type=finite_float)))
    allow_poor_transmission: bool = field(default=False, metadata=cli(Option(
        "--allow-poor-transmission", "build a device whose transmission angle leaves the limits, printing its "
        "angles", const=True)))
    handle_deg: float = field(default=90.0, metadata=cli(Option(
        "--handle-deg", "direction of the handle's shaft from O2, deg from O2->O4, in [-360, 360] (default: "
        "{default}, straight up)", metavar="DEG", type=finite_float)))
    handle_arm_mm: float = field(default=100.0, metadata=cli(Option(
        "--handle-arm-mm", f"the handle's arm, shaft to grip, mm, in [{MIN_HANDLE_ARM_MM:g}, {MAX_HANDLE_ARM_MM:g}] "
        "(default: {default})", metavar="MM", type=finite_float)))

    def __post_init__(self):
        o = type(self).__name__
        top = 1000.0 * MAX_LINK_LENGTH_M
        for name in ("ground_mm", "coupler_mm", "rocker_mm"):
            _number(o, name, getattr(self, name), 0.0, top, "mm")
        if not isinstance(self.crank_mm, tuple) or not 1 <= len(self.crank_mm) <= MAX_SETTINGS:
            raise ValueError(f"{o}.crank_mm = {self.crank_mm!r}: expected 1..{MAX_SETTINGS} crank lengths, mm")
        for v in self.crank_mm:
            _number(o, "crank_mm", v, 0.0, top, "mm")
        if len({round(v, 1) for v in self.crank_mm}) != len(self.crank_mm):
            raise ValueError(f"{o}.crank_mm = {self.crank_mm!r}: the settings' crank lengths repeat (to 0.1 mm)")
        if self.setting_labels and len(self.setting_labels) != len(self.crank_mm):
            raise ValueError(f"{o}.setting_labels = {self.setting_labels!r}: expected one per crank length "
                             f"({len(self.crank_mm)}) or none")
        _number(o, "load_n", self.load_n, 0.0, MAX_LOAD_FORCE_N, "N")
        _number(o, "load_arm_mm", self.load_arm_mm, 0.0, 1000.0 * MAX_LOAD_ARM_M, "mm")
        _number(o, "load_direction_deg", self.load_direction_deg, -360.0, 360.0, "deg", lo_open=False)
        if self.tube_mm is not None:
            if not isinstance(self.tube_mm, tuple) or len(self.tube_mm) != 3:
                raise ValueError(f"{o}.tube_mm = {self.tube_mm!r}: expected (width, height, wall) in mm")
            for v in self.tube_mm:
                _number(o, "tube_mm", v, 0.0, 1000.0 * MAX_TUBE_M, "mm")
            if self.tube_mm[2] >= 0.5 * min(self.tube_mm[:2]):
                raise ValueError(f"{o}.tube_mm = {self.tube_mm!r}: the wall must be < half the smaller outer "
                                 "dimension")
        _number(o, "allowed_swing_deg", self.allowed_swing_deg, 0.0, MAX_ALLOWED_SWING_DEG, "deg")
        _number(o, "crank_deg", self.crank_deg, -360.0, 360.0, "deg", lo_open=False)
        _number(o, "chain_centre_mm", self.chain_centre_mm, MIN_CHAIN_CENTRE_MM, MAX_CHAIN_CENTRE_MM, "mm",
                lo_open=False)
        _number(o, "handle_deg", self.handle_deg, -360.0, 360.0, "deg", lo_open=False)
        _number(o, "handle_arm_mm", self.handle_arm_mm, MIN_HANDLE_ARM_MM, MAX_HANDLE_ARM_MM, "mm", lo_open=False)
        n = self.clearance_points
        if isinstance(n, bool) or not isinstance(n, int) or not MIN_CLEARANCE_POINTS <= n <= MAX_CLEARANCE_POINTS:
            raise ValueError(f"{o}.clearance_points = {n!r}: expected a whole number in "
                             f"{MIN_CLEARANCE_POINTS}..{MAX_CLEARANCE_POINTS} (at most 1 deg apart)")
        if not isinstance(self.transmission_deg, tuple) or len(self.transmission_deg) != 2:
            raise ValueError(f"{o}.transmission_deg = {self.transmission_deg!r}: expected (min, max) in deg")
        lo, hi = self.transmission_deg
        _number(o, "transmission_deg", lo, 0.0, 90.0, "deg", lo_open=False)
        _number(o, "transmission_deg", hi, 90.0, 180.0, "deg", lo_open=False)
        if not isinstance(self.allow_poor_transmission, bool):
            raise ValueError(f"{o}.allow_poor_transmission = {self.allow_poor_transmission!r}: expected true or false")
        if self.layers is not None:
            self._check_layers(o)

    def _check_layers(self, o):
        if (not isinstance(self.layers, tuple) or len(self.layers) != 4
                or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 7 for v in self.layers)):
            raise ValueError(f"{o}.layers = {self.layers!r}: expected 4 plane indices 0..7 (ground, crank, "
                             "coupler, rocker)")
        g, c, k, r = self.layers
        for a, b, joint in ((g, c, "O2"), (c, k, "A"), (k, r, "B"), (r, g, "O4")):
            if a == b:
                raise ValueError(f"{o}.layers = {self.layers!r}: the two links joined at {joint} must lie in "
                                 "different planes")
        if g != 0 or 0 in (c, k, r):
            raise ValueError(f"{o}.layers = {self.layers!r}: the ground is the frame plate, plane 0, behind every "
                             "link; the crank, coupler and rocker take planes 1..7")

    @property
    def load(self) -> ExternalLoad:
        return ExternalLoad(force_n=self.load_n, direction_deg=self.load_direction_deg,
                            arm_m=self.load_arm_mm / 1000.0)

    def lengths_mm(self, setting: int = 0) -> tuple:
        """(r1, r2, r3, r4) of one crank setting, mm."""
        return (self.ground_mm, self.crank_mm[setting], self.coupler_mm, self.rocker_mm)

    def label(self, setting: int) -> str:
        return str(self.setting_labels[setting]) if self.setting_labels else f"{round(self.crank_mm[setting], 1):g} mm"


def build(config: BuildConfig):
    """The checked build of ``config`` (:class:`studies.build.parts.Build`); raises
    :class:`BuildRefused` (a ValueError) naming what cannot be built."""
    from .parts import derive

    return derive(config)
