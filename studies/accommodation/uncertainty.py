"""How far the share fitted can move with the model's uncertain inputs: an outer Monte Carlo
over the inputs on the closed form (:mod:`studies.accommodation.closed_form`), and a tornado.

**The inputs and their distributions** (:class:`UncertaintyConfig`, one draw per row, its
own seed, independent of the people's):

* Soucie's eight means (dorsi- and plantarflexion per sex and age band): each normal about
  the published mean with the standard error its 95 % CI implies, (hi - lo) / (2 x 1.96);
* the SD of the ankle limits: between Boone & Azen's 4.1 / 5.9 deg and Roaas & Andersson's
  5.8 / 7.5 deg, sd = sd_BA + t (sd_RA - sd_BA) with t uniform on [0, 1] for both motions at
  once (the two sources bracket the SDs Soucie's own CIs imply at equal group sizes,
  formulation.population_data.soucie_implied_sd_deg);
* the plantar-dorsi correlation: uniform on ``pd_correlation_range`` (-0.3, 0.3; no
  published value);
* the build: every setting's swing off by its own amount, uniform on +-``build_tolerance_deg``
  (1 deg: the build pack's hole-spacing tolerance of +-0.47 mm holds the swing within it).

**The share under a draw.** The run's people are kept as they were drawn, with what does
not depend on the ankle limits (sex, age band, and which settings pass torque, stress and
fit: the ``patterns`` of :class:`studies.accommodation.study.Tally`); only the ankle limits'
distribution changes, and the chance that each pattern is fitted is the closed form. So a
draw costs one quadrature per pattern, not a population, and at the nominal inputs the
closed form is the sampled share without its sampling noise (the two are reported side by
side). What it holds fixed: under the build tolerance, torque, stress and fit keep their
verdicts at the nominal swing (on the paper's linkage the peak hand torque is at most 3.4
N m against 12.2 N m available even at an early paretic arm, so 1 deg cannot move them).

The interval is the 2.5 and 97.5 percentiles of the ``draws`` shares; the sampling interval
of the run is separate (at 100 000 people it is a tenth of this one). The tornado: the share
at each input's low and high end, the others at their nominal values, largest spread first.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from formulation import population_data as pdata

from ..command import Option, cli
from .closed_form import fit_probability

SD_RANGE = ("boone_azen", "roaas_andersson")
MOTIONS = ("dorsiflexion", "plantarflexion")
INPUTS = ("dorsiflexion means", "plantarflexion means", "SD of the ankle limits", "plantar-dorsi correlation",
          "build tolerance")
MAX_DRAWS = 100_000
CURVE_DRAWS = 200  # the share-versus-swing band: the first 200 outer draws at every swing
CURVE_NODES = 4  # quadrature nodes a piece for the curve: within 4e-5 of the converged share, finer than a line


@dataclass(frozen=True)
class UncertaintyConfig:
    """The outer Monte Carlo: how many draws, its seed, and the inputs' ranges (module docstring)."""

    draws: int = field(default=2000, metadata=cli(Option(
        "--uncertainty-draws", f"draws of the model's uncertain inputs for the share's interval, 10..{MAX_DRAWS} "
        "(default: {default})", type=int)))
    seed: int = field(default=0, metadata=cli(Option(
        "--uncertainty-seed", "seed of those draws, 0..2**32-1 (default: {default})", type=int)))
    build_tolerance_deg: float = 1.0
    pd_correlation_range: tuple = pdata.pd_correlation_bounds()

    def __post_init__(self):
        if isinstance(self.draws, bool) or not isinstance(self.draws, int) or not 10 <= self.draws <= MAX_DRAWS:
            raise ValueError(f"draws = {self.draws!r}: expected a whole number in 10..{MAX_DRAWS}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**32:
            raise ValueError(f"seed = {self.seed!r}: expected a whole number in 0..2**32-1")
        if not 0.0 <= self.build_tolerance_deg <= 10.0:
            raise ValueError(f"build_tolerance_deg = {self.build_tolerance_deg!r}: expected a number in [0, 10] deg")
        lo, hi = self.pd_correlation_range
        if not -0.9 <= lo <= hi <= 0.9:
            raise ValueError(f"pd_correlation_range = {self.pd_correlation_range!r}: expected -0.9 <= lo <= hi <= 0.9")


@dataclass(frozen=True)
class Inputs:
    """Values of the uncertain inputs for ``n`` draws (arrays with a leading axis of n)."""

    means: dict  # (motion, sex, band) -> (n,) deg
    sd_t: np.ndarray  # (n,): 0 = Boone & Azen's SDs, 1 = Roaas & Andersson's
    rho: np.ndarray  # (n,)
    swing_error: np.ndarray  # (n, settings) deg

    def __len__(self) -> int:
        return len(self.rho)

    def sd_deg(self, motion: str) -> np.ndarray:
        lo, hi = (pdata.rom_sd_deg(motion, src) for src in SD_RANGE)
        return lo + self.sd_t * (hi - lo)


def _groups():
    return [(s, b) for s in ("female", "male") for b in pdata.AGE_BANDS]


def nominal(n_settings: int, rom_sd: str = "boone_azen", pd_correlation: float = 0.0, n: int = 1) -> Inputs:
    """The inputs as the run drew its people."""
    means = {(m, s, b): np.full(n, pdata.rom_mean_deg(m, s, b)) for m in MOTIONS for s, b in _groups()}
    return Inputs(means, np.full(n, float(SD_RANGE.index(rom_sd))), np.full(n, float(pd_correlation)),
                  np.zeros((n, n_settings)))


def draw(config: UncertaintyConfig, n_settings: int) -> Inputs:
    """``config.draws`` draws of the inputs (module docstring), in this order from the seed's
    generator: the eight means (motions, then sexes, then bands), t, rho, the swing errors."""
    rng = np.random.default_rng(np.random.SeedSequence(config.seed))
    keys = [(m, s, b) for m in MOTIONS for s, b in _groups()]
    z = rng.standard_normal((config.draws, len(keys)))
    means = {k: pdata.rom_mean_deg(*k) + mean_standard_error_deg(*k) * z[:, i] for i, k in enumerate(keys)}
    t = rng.random(config.draws)
    lo, hi = config.pd_correlation_range
    rho = lo + (hi - lo) * rng.random(config.draws)
    tol = config.build_tolerance_deg
    errors = -tol + 2.0 * tol * rng.random((config.draws, n_settings))
    return Inputs(means, t, rho, errors)


def mean_standard_error_deg(motion: str, sex: str, band: str) -> float:
    """The standard error of Soucie's mean that its 95 % CI implies."""
    return (pdata.value(f"{motion}_deg", sex, band, "ci95_hi") - pdata.value(f"{motion}_deg", sex, band, "ci95_lo")) \
        / (2.0 * pdata.Z975)


def pattern_shares(patterns: dict, swings_deg, inputs: Inputs, mounting: str, use_fraction: float,
                   end_margin_deg: float = 0.0) -> dict:
    """{(sex, band): (people, fitted expected per draw)} from the run's ``patterns``
    ((sex, band, size mask) -> people) under ``inputs``."""
    swings = np.asarray(swings_deg, dtype=float)[None, :] + inputs.swing_error
    out = {}
    for (sex, band, mask), count in sorted(patterns.items()):
        chosen = [k for k in range(swings.shape[1]) if mask >> k & 1]
        p = fit_probability(swings[:, chosen], inputs.means[("dorsiflexion", sex, band)], inputs.sd_deg("dorsiflexion"),
                            inputs.means[("plantarflexion", sex, band)], inputs.sd_deg("plantarflexion"), inputs.rho,
                            mounting, use_fraction, end_margin_deg)
        people, fitted = out.get((sex, band), (0, 0.0))
        out[(sex, band)] = (people + count, fitted + count * p)
    return out


def _share(groups: dict) -> np.ndarray:
    return sum(f for _, f in groups.values()) / sum(n for n, _ in groups.values())


def _ends(n_settings: int, config: UncertaintyConfig, rom_sd: str, pd_correlation: float) -> list:
    """(input, low description, low Inputs, high description, high Inputs) per input of :data:`INPUTS`."""
    def at(**change):
        return dataclasses.replace(nominal(n_settings, rom_sd, pd_correlation), **change)

    def means(motion, stat):
        base = nominal(n_settings, rom_sd, pd_correlation).means
        return {**base, **{(motion, s, b): np.array([pdata.value(f"{motion}_deg", s, b, stat)]) for s, b in _groups()}}

    lo, hi = config.pd_correlation_range
    tol = config.build_tolerance_deg
    return [(INPUTS[0], "every CI's low end", at(means=means("dorsiflexion", "ci95_lo")), "every CI's high end",
             at(means=means("dorsiflexion", "ci95_hi"))),
            (INPUTS[1], "every CI's low end", at(means=means("plantarflexion", "ci95_lo")), "every CI's high end",
             at(means=means("plantarflexion", "ci95_hi"))),
            (INPUTS[2], "Boone & Azen 4.1 / 5.9 deg", at(sd_t=np.array([0.0])), "Roaas & Andersson 5.8 / 7.5 deg",
             at(sd_t=np.array([1.0]))),
            (INPUTS[3], f"{lo:g}", at(rho=np.array([lo])), f"{hi:g}", at(rho=np.array([hi]))),
            (INPUTS[4], f"every swing -{tol:g} deg", at(swing_error=np.full((1, n_settings), -tol)),
             f"every swing +{tol:g} deg", at(swing_error=np.full((1, n_settings), tol)))]


def propagate(patterns: dict, swings_deg, mounting: str, use_fraction: float, end_margin_deg: float = 0.0,
              rom_sd: str = "boone_azen", pd_correlation: float = 0.0,
              config: UncertaintyConfig | None = None) -> dict:
    """The share's uncertainty from the inputs (module docstring): the nominal closed form, the
    interval and median of the outer draws, per sex and age band too, and the tornado."""
    config = config or UncertaintyConfig()
    k = len(swings_deg)
    args = (swings_deg, mounting, use_fraction, end_margin_deg)
    base = float(_share(pattern_shares(patterns, *args[:1], nominal(k, rom_sd, pd_correlation), *args[1:]))[0])
    groups = pattern_shares(patterns, swings_deg, draw(config, k), mounting, use_fraction, end_margin_deg)
    shares = _share(groups)
    tornado = []
    for name, lo_text, lo_in, hi_text, hi_in in _ends(k, config, rom_sd, pd_correlation):
        lo, hi = (float(_share(pattern_shares(patterns, swings_deg, i, mounting, use_fraction, end_margin_deg))[0])
                  for i in (lo_in, hi_in))
        tornado.append({"input": name, "low": lo_text, "share_low": lo, "high": hi_text, "share_high": hi,
                        "spread": max(lo, hi, base) - min(lo, hi, base)})
    tornado.sort(key=lambda row: -row["spread"])
    lo_t, hi_t = config.pd_correlation_range
    return {"method": "outer Monte Carlo over the inputs on the closed form, people as drawn", "draws": config.draws,
            "seed": config.seed, "closed_form_share": base, "share_ci95": _interval(shares),
            "share_median": float(np.median(shares)),
            "by_group": [{"sex": s, "age_band": b, "share_ci95": _interval(f / n)}
                         for (s, b), (n, f) in sorted(groups.items())],
            "inputs": {"means": "normal about Soucie's means, SE from their 95 % CIs",
                       "sd": "uniform between Boone & Azen 4.1 / 5.9 and Roaas & Andersson 5.8 / 7.5 deg",
                       "pd_correlation": [lo_t, hi_t], "build_tolerance_deg": config.build_tolerance_deg},
            "tornado": tornado}


def _interval(shares) -> list:
    return [float(v) for v in np.percentile(shares, [2.5, 97.5])]


def share_curve(swings_deg, group_people: dict, mounting: str, use_fraction: float, end_margin_deg: float = 0.0,
                config: UncertaintyConfig | None = None, rom_sd: str = "boone_azen", pd_correlation: float = 0.0,
                curve_draws: int = CURVE_DRAWS) -> dict:
    """For one-setting devices of each swing of ``swings_deg`` that pass torque, stress and fit
    for everyone: the nominal share, and the 2.5 / 97.5 percentiles over the first
    ``curve_draws`` outer draws, for the people of ``group_people`` ((sex, band) -> people)
    and per group (``groups``)."""
    config = config or UncertaintyConfig()
    grid = np.asarray(swings_deg, dtype=float)
    drawn = _first(draw(config, 1), min(curve_draws, config.draws))
    base = nominal(1, rom_sd, pd_correlation)
    total_n = sum(group_people.values())
    everyone = {"nominal": np.zeros(len(grid)), "draws": np.zeros((len(drawn), len(grid)))}
    groups = {}
    for (sex, band), n in sorted(group_people.items()):
        nom = _grid_probability(base, sex, band, grid, mounting, use_fraction, end_margin_deg)[0]
        per_draw = _grid_probability(drawn, sex, band, grid, mounting, use_fraction, end_margin_deg)
        groups[(sex, band)] = {"nominal": nom, "ci95": np.percentile(per_draw, [2.5, 97.5], axis=0)}
        everyone["nominal"] += n * nom / total_n
        everyone["draws"] += n * per_draw / total_n
    return {"swings_deg": grid, "groups": groups,
            "everyone": {"nominal": everyone["nominal"],
                         "ci95": np.percentile(everyone["draws"], [2.5, 97.5], axis=0)}}


def _first(inputs: Inputs, n: int) -> Inputs:
    return Inputs({k: v[:n] for k, v in inputs.means.items()}, inputs.sd_t[:n], inputs.rho[:n], inputs.swing_error[:n])


def _grid_probability(inputs: Inputs, sex, band, grid, mounting, use_fraction, end_margin_deg) -> np.ndarray:
    """(draws, swings): Pr(fit) of a one-setting device of each swing of ``grid``."""
    b, g = len(inputs), len(grid)
    swings = (grid[None, :] + inputs.swing_error[:, :1]).reshape(-1, 1)

    def each(v):
        return np.repeat(np.asarray(v, dtype=float), g)

    p = fit_probability(swings, each(inputs.means[("dorsiflexion", sex, band)]), each(inputs.sd_deg("dorsiflexion")),
                        each(inputs.means[("plantarflexion", sex, band)]), each(inputs.sd_deg("plantarflexion")),
                        each(inputs.rho), mounting, use_fraction, end_margin_deg, nodes=CURVE_NODES)
    return p.reshape(b, g)
