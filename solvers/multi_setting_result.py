"""What the cohort device's NLP returns: one :class:`MultiSettingResult` (scipy's OptimizeResult
names) with a :class:`DeviceSetting` per swing setting, each checked on the fine grid."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .json_data import SOLVER_ROWS
from .result import SolveResult


@dataclass(frozen=True)
class DeviceSetting:
    """One swing setting of the cohort device, checked on the fine grid."""

    target_range_deg: float
    crank_mm: float
    lengths_mm: tuple  # r1, r2_k, r3, r4
    rocker_range_deg: float  # closed form (dead centres)
    transmission_angle_extremes_deg: tuple  # closed form
    max_input_torque_nm: float  # fine grid, on the crank
    max_hand_torque_nm: float  # fine grid, through the chain
    hand_capacity_nm: float
    max_violation: float  # fine grid, every group of verify() and the hand torque
    worst_group: str | None
    verified: bool
    constraints: dict = field(default_factory=dict, repr=False, metadata={SOLVER_ROWS: True})  # group -> list


@dataclass(frozen=True)
class MultiSettingResult(SolveResult):
    """The cohort device's result; ``x`` = (r1, r3, r4, r2_1..r2_K) mm, ``fun`` in the
    objective's reporting unit on the fine grid (torque: crank N m); one
    :class:`DeviceSetting` per swing setting."""

    settings: tuple = ()

    @property
    def common_mm(self) -> tuple:
        """Ground, coupler, rocker, mm."""
        return tuple(self.x[:3])

    @property
    def cranks_mm(self) -> tuple:
        return tuple(self.x[3:])

    @property
    def max_violation(self) -> float:
        return max((s.max_violation for s in self.settings), default=math.inf)

    @property
    def max_hand_torque_nm(self) -> float:
        return max((s.max_hand_torque_nm for s in self.settings), default=math.nan)

    def derived(self) -> dict:
        return {"common_mm": list(self.common_mm), "cranks_mm": list(self.cranks_mm),
                "max_violation": self.max_violation, "max_hand_torque_nm": self.max_hand_torque_nm}
