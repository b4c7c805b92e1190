"""Start points for the local solver: scrambled Sobol points (scipy.stats.qmc) in the
length box, kept only when the linkage is a crank-rocker with the configured margin."""
from __future__ import annotations

import numpy as np
from scipy.stats import qmc

from formulation.grashof import crank_rotation_margins
from formulation.problem import ProblemConfig


def crank_rocker_starts(n: int, config: ProblemConfig, seed: int = 0, max_draws: int = 1 << 20) -> np.ndarray:
    """``n`` crank-rocker start designs, mm, shape (n, 4); reproducible from ``seed``.

    With a fixed ground length (``config.ground_mm``) r1 is set to it.
    """
    if n < 1:
        raise ValueError(f"n = {n!r}: expected at least one start")
    sampler = qmc.Sobol(d=4, scramble=True, seed=seed)
    margin = config.grashof_margin_mm
    kept: list[np.ndarray] = []
    drawn = 0
    while sum(len(k) for k in kept) < n:
        if drawn >= max_draws:
            raise RuntimeError(f"only {sum(len(k) for k in kept)} crank-rocker starts in {drawn} draws")
        batch = qmc.scale(sampler.random(1024), config.lower_mm, config.upper_mm)
        drawn += len(batch)
        if config.ground_mm is not None:
            batch[:, 0] = config.ground_mm
        m = np.stack(crank_rotation_margins(*batch.T))
        kept.append(batch[np.all(m > margin, axis=0)])
    return np.concatenate(kept)[:n]
