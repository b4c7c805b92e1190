"""A study whose one case waits until a file exists (at most ``wait_s``), for the engine's
tests of waiting for one study of a batch while another still runs (``gate_study``, with
``tests/`` on the path)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class GateConfig:
    gate: str
    wait_s: float = 60.0


@dataclass(frozen=True)
class Case:
    index: int = 0

    @property
    def name(self) -> str:
        return "gate"


def plan(config: GateConfig) -> list[Case]:
    return [Case()]


def settings_key(config: GateConfig) -> str:
    return "gate"


def solve_case(case: Case, config: GateConfig, cache: dict) -> dict:
    deadline = time.monotonic() + config.wait_s
    while not Path(config.gate).exists():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{config.gate} did not appear within {config.wait_s} s")
        time.sleep(0.05)
    return {"opened": True}
