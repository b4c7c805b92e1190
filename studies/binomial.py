"""The Wilson score interval of a binomial proportion: the success rates the studies report
(robustness: verified starts out of K; tolerance: the share of built devices that swing the
prototype's 84 deg)."""
from __future__ import annotations

import math

WILSON_Z = 1.959963984540054  # the standard normal's 97.5 % quantile: a two-sided 95 % interval


def wilson_interval(successes: int, n: int, z: float = WILSON_Z) -> tuple[float, float] | None:
    """The Wilson score interval of a binomial proportion (95 % for the default z), or None
    for n = 0. Unlike p +- z sqrt(p(1-p)/n) it stays inside [0, 1] and is not empty at 0/n
    or n/n."""
    if n == 0:
        return None
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    # at 0/n and n/n an end is exactly 0 or 1 (centre -+ half cancel), not 1e-16 off it
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)
