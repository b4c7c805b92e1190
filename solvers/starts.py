"""Start points for the local solver: scrambled Sobol points (scipy.stats.qmc) in the
length box, kept only when the linkage is a crank-rocker with the configured margin."""
from __future__ import annotations

import numpy as np

from formulation.design import LinkLengths
from formulation.grashof import crank_rotation_margins
from formulation.problem import ProblemConfig


def crank_rocker_starts(n: int, config: ProblemConfig, seed: int = 0, max_draws: int = 1 << 20) -> np.ndarray:
    """``n`` crank-rocker start designs, mm, shape (n, 4); reproducible from ``seed``.

    With a fixed ground length (``config.ground_mm``) r1 is set to it.
    """
    # scipy.stats takes ~0.25 s to import; imported here, not at the top, so that the
    # modules that import this one (every IPOPT run of the CLI) do not pay for it unless
    # starts are drawn (tests/test_startup.py)
    from scipy.stats import qmc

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


#: Start generators of the robustness study: how the K starts of a local solver are drawn.
START_GENERATORS = ("sobol", "uniform", "paper-perturbed", "non-crank-rocker")
PAPER_LENGTHS_MM = tuple(float(v) for v in LinkLengths.paper().as_mm())


def _in_box(batch: np.ndarray, config: ProblemConfig) -> np.ndarray:
    if config.ground_mm is not None:
        batch[:, 0] = config.ground_mm
    return batch


def generated_starts(kind: str, n: int, config: ProblemConfig, seed: int = 0,
                     perturbation_mm: float = 10.0, max_draws: int = 1 << 20) -> np.ndarray:
    """``n`` start designs, mm, shape (n, 4), reproducible from ``seed``; with a fixed
    ground (``config.ground_mm``) r1 is set to it.

    * ``sobol``: scrambled Sobol points in the length box, crank-rockers only
      (:func:`crank_rocker_starts`);
    * ``uniform``: independent uniform points in the box, crank-rockers only;
    * ``paper-perturbed``: the paper's 280/104/235/164 mm plus normal errors of
      ``perturbation_mm`` per link, clipped to the box (crank-rockers or not);
    * ``non-crank-rocker``: uniform points in the box that are *not* crank-rockers with the
      configured margin: can the solver recover from an infeasible start?
    """
    if kind not in START_GENERATORS:
        raise ValueError(f"start generator = {kind!r}: expected one of {START_GENERATORS}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n = {n!r}: expected at least one start")
    if kind == "sobol":
        return crank_rocker_starts(n, config, seed=seed, max_draws=max_draws)
    rng = np.random.default_rng(seed)
    lo, hi = config.lower_mm, config.upper_mm
    if kind == "paper-perturbed":
        batch = np.asarray(PAPER_LENGTHS_MM) + rng.normal(0.0, perturbation_mm, size=(n, 4))
        return _in_box(np.clip(batch, lo, hi), config)
    want_crank_rocker = kind == "uniform"
    kept: list[np.ndarray] = []
    drawn = 0
    while sum(len(k) for k in kept) < n:
        if drawn >= max_draws:
            raise RuntimeError(f"only {sum(len(k) for k in kept)} {kind} starts in {drawn} draws")
        batch = _in_box(rng.uniform(lo, hi, size=(1024, 4)), config)
        drawn += len(batch)
        ok = np.all(np.stack(crank_rotation_margins(*batch.T)) > config.grashof_margin_mm, axis=0)
        kept.append(batch[ok if want_crank_rocker else ~ok])
    return np.concatenate(kept)[:n]
