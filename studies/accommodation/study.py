"""Who in a population a device fits, on the study engine (:mod:`studies.engine`).

The people are cut into blocks of ``block_size``; a block is one case: its people are drawn
in the worker from the block's own stream (:func:`studies.accommodation.population.block_rng`)
and checked there, and its record holds every person's inputs and verdicts as columns. A
run killed part way keeps its finished blocks; the same command then draws and checks only
the rest, and the records (so the outputs) are the same on every executor.

Two kinds of run share the plan and the people:

* a device (``settings_mm``: one setting for a fixed device, or the crank holes of a device
  with a common linkage): per person and setting the hand torque and a bitmask of the
  verdicts of :data:`studies.accommodation.check.VERDICTS`;
* the optimiser's candidates (``candidates``: the common linkage and the candidate step):
  per person the interval [lo, hi] of candidate indices that fit them
  (:mod:`studies.accommodation.settings`), checked to be exactly the candidates that pass.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from formulation.design import Design, LinkLengths
from formulation.grashof import describe_failure
from formulation.paper_values import PAPER_LENGTHS_MM
from formulation.patient import FOOT_LENGTHS, LoadModel
from formulation.population_data import AGE_BANDS, PARETIC_STAGES, ROM_SD_SOURCES

from .. import engine
from ..command import Option, cli
from ..engine.provenance import config_digest
from ..validate import FieldError, finite_float
from . import check, population, settings

BLOCK_SIZE = 5000  # people per record (about 1.5 MB of JSON)
MAX_PEOPLE = 10_000_000
MOUNTINGS = ("window_centre", "neutral")
MAX_SETTINGS = 6
MAX_PD_CORRELATION = 0.9
MAX_END_MARGIN_DEG = 20.0
INPUT_COLUMNS = population.COLUMNS


@dataclass(frozen=True)
class PeopleBlock:
    """One case: people ``first`` .. ``first + size - 1`` of the run, block ``index``."""

    name: str
    index: int
    first: int
    size: int


def _design_setting(lengths_mm, current) -> tuple:
    """``--design R1 R2 R3 R4``: the device as it is, one setting."""
    return (tuple(lengths_mm),)


def _swing_settings(swings_deg, current) -> tuple:
    """``--settings-deg``: one verified setting per swing, of the common linkage (ground,
    coupler, rocker) of the design given (or the paper's)."""
    r1, _, r3, r4 = current["settings_mm"][0]
    return tuple(settings.device_settings((r1, r3, r4), swings_deg))


@dataclass(frozen=True)
class AccommodationConfig(engine.RunsOnExecutor):
    """The people (``people``, ``seed``, the population's ``sex``, ``age_band``, ``rom_sd``, the
    plantar-dorsi ``pd_correlation`` and strength: ``strength_fraction`` or ``paretic``), the
    load model's foot length, how the foot plate is mounted, the ``use_fraction`` of the range
    a setting must exercise, the ``end_margin_deg`` it must keep clear of each end, and what
    is checked: the device ``settings_mm`` (one 4-tuple per setting, mm) or, for the
    optimiser, ``candidates`` = (r1, r3, r4 in mm, candidate step in deg). The fields' metadata
    are options of ``ankle-design accommodation`` (:mod:`studies.accommodation.cli`)."""

    people: int = field(default=10_000, metadata=cli(Option(
        "--people", f"people drawn, 1..{MAX_PEOPLE} (default: {{default}})", type=int)))
    seed: int = field(default=0, metadata=cli(Option(
        "--seed", "seed of the population, 0..2**32-1 (default: {default})", type=int)))
    sex: str = field(default="both", metadata=cli(Option(
        "--sex", "draw women, men or both (half each) (default: {default})", choices=population.SEX_CHOICES)))
    age_band: str = field(default="both", metadata=cli(Option(
        "--age-band", "age band of the ankle norms and of the height-mass correlation (both: half each) (default: "
        "{default})", choices=("both", *AGE_BANDS))))
    rom_sd: str = field(default="boone_azen", metadata=cli(Option(
        "--rom-sd", "the ankle limits' SD assumed (Soucie 2011 gives none): Boone & Azen 4.1 / 5.9 deg, Roaas & "
        "Andersson 5.8 / 7.5 deg (default: {default})", choices=ROM_SD_SOURCES)))
    strength_fraction: float = field(default=1.0, metadata=cli(Option(
        "--strength-fraction", "every arm's torque as this fraction of the paper's 71 / 33 N m, in (0, 1] (default: "
        "{default})", type=finite_float, group="strength")))
    paretic: str | None = field(default=None, metadata=cli(Option(
        "--paretic", "a paretic arm: the fraction uniform on Stock 2019's 0.37-0.43 (early) or 0.74-0.80 (late) "
        "(default: healthy)", choices=PARETIC_STAGES, group="strength")))
    foot_length: str = field(default="ansur", metadata=cli(Option(
        "--foot-length", "foot length on stature for the load arm: measured ANSUR II lines or de Leva's ratios "
        "(default: {default})", choices=FOOT_LENGTHS)))
    pd_correlation: float = field(default=0.0, metadata=cli(Option(
        "--pd-correlation", f"correlation of a person's plantar- and dorsiflexion limits, in [-{MAX_PD_CORRELATION:g}, "
        f"{MAX_PD_CORRELATION:g}] (none published) (default: {{default}})", type=finite_float)))
    mounting: str = field(default="window_centre", metadata=cli(Option(
        "--mounting", "how the foot plate sits in the ankle's window (default: {default})", choices=MOUNTINGS)))
    use_fraction: float = field(default=0.8, metadata=cli(Option(
        "--use-fraction", "a setting fits only if its swing is at least this fraction of the person's P + D, in "
        "[0, 1] (default: {default})", type=finite_float)))
    end_margin_deg: float = field(default=0.0, metadata=cli(Option(
        "--end-margin-deg", f"the swing must stop this far short of each passive end-range, deg, in [0, "
        f"{MAX_END_MARGIN_DEG:g}] (default: {{default}}: driven to both ends)", type=finite_float)))
    # --design first: --settings-deg then takes its common linkage
    settings_mm: tuple = field(default=(tuple(PAPER_LENGTHS_MM),), metadata=cli(
        Option("--design", f"the device's ground, crank, coupler and rocker, mm (default: the paper's "
               f"{list(PAPER_LENGTHS_MM)})", metavar=("R1", "R2", "R3", "R4"), nargs=4, type=finite_float,
               parse=_design_setting),
        Option("--settings-deg", f"crank settings of one common linkage (the --design's ground, coupler and "
               f"rocker), 1..{MAX_SETTINGS} swings in deg, each verified on the 0.01 deg grid (default: the --design "
               "as it is)", metavar="DEG", nargs="+", type=finite_float, parse=_swing_settings, group="device")))
    candidates: tuple | None = None
    block_size: int = field(default=BLOCK_SIZE, metadata=cli(Option(
        "--block-size", "people per record, 1..1000000 (default: {default})", type=int)))
    check_points: int = 3600
    jobs: int | None = 1
    scheduler: str | None = None

    def __post_init__(self):
        def whole(name, lo, hi):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise ValueError(f"{name} = {v!r}: expected a whole number in {lo}..{hi}")

        whole("people", 1, MAX_PEOPLE)
        whole("seed", 0, 2**32 - 1)
        whole("block_size", 1, 1_000_000)
        whole("check_points", 360, 36_000)
        for name, valid in (("sex", population.SEX_CHOICES), ("age_band", ("both", *AGE_BANDS)),
                            ("rom_sd", ROM_SD_SOURCES), ("mounting", MOUNTINGS),
                            ("paretic", (None, *PARETIC_STAGES))):
            if getattr(self, name) not in valid:
                raise ValueError(f"{name} = {getattr(self, name)!r}: expected one of "
                                 f"{', '.join(str(v) for v in valid)}")
        if not 0.0 < self.strength_fraction <= 1.0:
            raise ValueError(f"strength_fraction = {self.strength_fraction!r}: expected a number in (0, 1]")
        if not 0.0 <= self.use_fraction <= 1.0:
            raise ValueError(f"use_fraction = {self.use_fraction!r}: expected a number in [0, 1]")
        if not -MAX_PD_CORRELATION <= self.pd_correlation <= MAX_PD_CORRELATION:
            raise ValueError(f"pd_correlation = {self.pd_correlation!r}: expected a number in "
                             f"[-{MAX_PD_CORRELATION:g}, {MAX_PD_CORRELATION:g}]")
        if not 0.0 <= self.end_margin_deg <= MAX_END_MARGIN_DEG:
            raise ValueError(f"end_margin_deg = {self.end_margin_deg!r}: expected a number in "
                             f"[0, {MAX_END_MARGIN_DEG:g}] deg")
        self._check_settings()
        self.load_model  # validates foot_length
        self.executor  # validates jobs and scheduler

    def _check_settings(self) -> None:
        """1..MAX_SETTINGS distinct settings (but for the optimiser's candidates), each a
        crank-rocker; refused naming ``settings_mm`` (the command line: the option)."""
        n = len(self.settings_mm)
        if self.candidates is None and not 1 <= n <= MAX_SETTINGS:
            raise FieldError(f"settings_mm: {n} settings; expected 1..{MAX_SETTINGS}", "settings_mm",
                             f"{{option}}: {n} values; expected 1..{MAX_SETTINGS} swings, deg")
        if len(set(map(tuple, self.settings_mm))) != n:
            raise FieldError(f"settings_mm = {self.settings_mm!r}: a setting repeats", "settings_mm",
                             "{option}: a setting repeats")
        for k, lengths in enumerate(self.settings_mm):
            try:
                why = describe_failure(LinkLengths.from_mm(*lengths))
            except (TypeError, ValueError) as exc:  # not four lengths, or one out of range
                why = f"expected four link lengths in mm ({' '.join(str(exc).split())})"
            if why is not None:
                shown = " ".join(f"{v:g}" for v in lengths)
                raise FieldError(f"settings_mm[{k}] = {tuple(lengths)!r}: {why}", "settings_mm",
                                 f"{{option}} = {shown}: {why}")

    @property
    def load_model(self) -> LoadModel:
        return LoadModel(foot_length=self.foot_length)

    def draw(self, case: PeopleBlock) -> dict:
        return population.draw_people(case.size, self.seed, case.first, self.sex, self.age_band, self.rom_sd,
                                      self.strength_fraction, self.paretic, self.pd_correlation)


def plan(config: AccommodationConfig) -> list[PeopleBlock]:
    n, size = config.people, config.block_size
    width = max(6, len(str(n)))
    return [PeopleBlock(f"people-{i:0{width}d}-{min(i + size, n) - 1:0{width}d}", i // size, i, min(size, n - i))
            for i in range(0, n, size)]


def case_config(config: AccommodationConfig) -> AccommodationConfig:
    """The config the workers get and the records keep: without where the blocks run."""
    return dataclasses.replace(config, jobs=1, scheduler=None)


def settings_key(config: AccommodationConfig) -> str:
    """Everything a block's record depends on besides the block (the number of people only
    picks the blocks)."""
    return config_digest(config, leave_out=("people",))


def case_cost(case: PeopleBlock, config: AccommodationConfig) -> float:
    return case.size * (2e-4 if config.candidates else 2e-5)


def _responses(config: AccommodationConfig, lengths: tuple, cache: dict) -> list:
    key = ("responses", lengths, config.check_points)
    if key not in cache:
        cache[key] = [check.setting_response(s, Design(), config.check_points) for s in lengths]
    return cache[key]


def candidate_table(config: AccommodationConfig) -> settings.Candidates:
    r1, r3, r4, step = config.candidates
    return settings.candidate_table((float(r1), float(r3), float(r4)), float(step))


def _inputs(people: dict, force, arm) -> dict:
    cols = {k: people[k].tolist() for k in INPUT_COLUMNS}
    cols["load_n"] = force.tolist()
    cols["load_arm_m"] = arm.tolist()
    return cols


def solve_case(case: PeopleBlock, config: AccommodationConfig, cache: dict) -> dict:
    """The block's people and, per person, the device's verdicts or the candidates' interval."""
    people = config.draw(case)
    force, arm = check.person_loads(people, config.load_model)
    if config.candidates is not None:
        return {"columns": {k: people[k].tolist() for k in ("sex", "age_band")},
                **candidate_intervals(config, people, force, arm, cache)}
    cols = _inputs(people, force, arm)
    for k, r in enumerate(_responses(config, tuple(tuple(s) for s in config.settings_mm), cache)):
        v = check.check_setting(r, people, force, arm, config.mounting, config.use_fraction, config.end_margin_deg)
        cols[f"s{k + 1}_hand_torque_nm"] = v["hand_torque_nm"].tolist()
        mask = sum(v[name].astype(np.int64) << bit for bit, name in enumerate(check.VERDICTS))
        cols[f"s{k + 1}_verdicts"] = mask.tolist()
    return {"columns": cols}


def candidate_intervals(config: AccommodationConfig, people: dict, force, arm, cache: dict) -> dict:
    """Per person lo, hi: the candidates j with lo <= j <= hi are exactly those that fit them
    (``lo`` from the use criterion, ``hi`` the last of the leading candidates that pass the
    torque, stress, range and fit criteria); raises when the passing candidates of a person
    are not that interval (the optimiser would then not be exact)."""
    table = candidate_table(config)
    responses = _responses(config, tuple(table.lengths(j) for j in range(len(table))), cache)
    rom = people["plantarflexion_deg"] + people["dorsiflexion_deg"]
    swings = np.array([r.swing_deg for r in responses])  # the settings' own swings, as the device run checks
    if np.any(np.diff(swings) <= 0):
        raise ValueError("the candidate settings' swings do not increase with the crank")
    lo = use_lower_index(swings, rom, config.use_fraction)
    upper = np.empty((len(responses), len(force)), dtype=bool)
    for j, r in enumerate(responses):
        v = check.check_setting(r, people, force, arm, config.mounting, config.use_fraction, config.end_margin_deg)
        upper[j] = v["torque"] & v["stress"] & v["range"] & v["fit"]
    leading = np.argmin(np.vstack([upper, np.zeros((1, len(force)), dtype=bool)]), axis=0)  # first failure
    if np.any(upper.sum(axis=0) != leading):
        bad = int(np.flatnonzero(upper.sum(axis=0) != leading)[0])
        raise ValueError(f"person {bad} of the block: the candidates passing torque, stress, range and fit are "
                         "not the leading ones; the interval optimiser does not apply")
    return {"lo": lo.tolist(), "hi": (leading - 1).tolist(), "rom_deg": rom.tolist(), "candidates": len(table)}


def use_lower_index(swings, rom, use_fraction: float) -> np.ndarray:
    """Per person the first candidate (of ascending ``swings``) that passes the use criterion,
    swing >= use_fraction x (P + D) (len(swings) when none does)."""
    return np.searchsorted(np.asarray(swings, dtype=float), use_fraction * np.asarray(rom, dtype=float), side="left")


# --- aggregation, one record at a time -------------------------------------------------------------

#: why a person is left out, each left-out person once: the first criterion (in the order of
#: check.VERDICTS) that no setting passes, or "between_settings" when every criterion passes at
#: some setting but never all at one (on the devices here: the window holds one hole's swing
#: and the use criterion wants another's)
LEFT_OUT_REASONS = (*check.VERDICTS, "between_settings")
#: the verdicts that do not depend on the ankle limits (what the uncertainty holds fixed per person)
SIZE_VERDICTS = ("torque", "stress", "fit")


@dataclass(frozen=True)
class Verdicts:
    """A record's people against a device: per setting and verdict, and what follows."""

    bits: dict  # verdict -> (settings, people) booleans
    overall: np.ndarray  # (settings, people): the setting passes every verdict
    some: dict  # verdict -> (people,): some setting passes it
    fitted: np.ndarray  # (people,): some setting passes every verdict
    reason: np.ndarray  # (people,): index into LEFT_OUT_REASONS, -1 for the fitted
    size_mask: np.ndarray  # (people,): bit k set when setting k passes every verdict of SIZE_VERDICTS


def verdicts_of(cols: dict, n_settings: int) -> Verdicts:
    masks = np.array([cols[f"s{k + 1}_verdicts"] for k in range(n_settings)], dtype=np.int64)
    bits = {name: (masks >> bit) & 1 == 1 for bit, name in enumerate(check.VERDICTS)}
    overall = masks == (1 << len(check.VERDICTS)) - 1
    some = {v: b.any(axis=0) for v, b in bits.items()}
    fitted = overall.any(axis=0)
    reason = np.where(fitted, -1, len(check.VERDICTS))  # between settings unless a criterion fails everywhere
    for i, v in reversed(list(enumerate(check.VERDICTS))):  # the first failing criterion wins
        reason = np.where(~fitted & ~some[v], i, reason)
    size_ok = np.logical_and.reduce([bits[v] for v in SIZE_VERDICTS])
    size_mask = np.sum(size_ok.astype(np.int64) << np.arange(n_settings)[:, None], axis=0)
    return Verdicts(bits, overall, some, fitted, reason, size_mask)


def _counts() -> dict:
    return {"people": 0, "fitted": 0, "failed": dict.fromkeys(check.VERDICTS, 0),
            "left_out": dict.fromkeys(LEFT_OUT_REASONS, 0)}


def _count(counts: dict, k, v: Verdicts) -> None:
    """Add the people ``k`` (booleans) of ``v`` to ``counts``."""
    counts["people"] += int(k.sum())
    counts["fitted"] += int(np.sum(v.fitted[k]))
    for name in check.VERDICTS:
        counts["failed"][name] += int(np.sum(~v.some[name][k]))
    for i, name in enumerate(LEFT_OUT_REASONS):
        counts["left_out"][name] += int(np.sum(v.reason[k] == i))


class Tally:
    """Over everyone (``whole``) and per sex and age band (``groups``: (sex, age band) ->
    counts): the people, the fitted, the people no setting passes per verdict (``failed``) and
    the left out by reason (``left_out``); ``patterns``: (sex, age band, size mask) -> people,
    what the propagated uncertainty needs."""

    def __init__(self):
        self.whole = _counts()
        self.groups: dict = {}
        self.patterns: dict = {}

    def add(self, sexes, bands, v: Verdicts) -> None:
        sexes, bands = np.asarray(sexes), np.asarray(bands)
        _count(self.whole, np.ones(len(sexes), dtype=bool), v)
        for key in sorted(set(zip(sexes.tolist(), bands.tolist()))):
            k = (sexes == key[0]) & (bands == key[1])
            _count(self.groups.setdefault(key, _counts()), k, v)
            masks, counts = np.unique(v.size_mask[k], return_counts=True)
            for mask, c in zip(masks.tolist(), counts.tolist()):
                self.patterns[(*key, mask)] = self.patterns.get((*key, mask), 0) + c


def aggregate(records, config: AccommodationConfig) -> Tally:
    """The device's tally over the records, streamed."""
    t = Tally()
    n_settings = len(config.settings_mm)
    for rec in records:
        cols = rec["result"]["columns"]
        t.add(cols["sex"], cols["age_band"], verdicts_of(cols, n_settings))
    return t


def interval_histograms(records, m: int, swings=None, use_fractions=()) -> tuple:
    """(exact, widened) (m, m) histograms of the people's candidate intervals, the people, and
    the exact histogram again for each of ``use_fractions`` (the use criterion's lower index
    recomputed from each person's P + D and the candidates' ``swings``; the upper one does not
    depend on it)."""
    exact = np.zeros((m, m), dtype=np.int64)
    widened = np.zeros((m, m), dtype=np.int64)
    other = {u: np.zeros((m, m), dtype=np.int64) for u in use_fractions}
    n = 0
    for rec in records:
        lo, hi = np.asarray(rec["result"]["lo"]), np.asarray(rec["result"]["hi"])
        n += len(lo)
        exact += settings.interval_histogram(lo, hi, m)
        wide_lo = np.maximum(lo - 1, 0)
        widened += settings.interval_histogram(np.where((hi >= lo - 1) & (lo < m), wide_lo, m), hi, m)
        for u in use_fractions:
            other[u] += settings.interval_histogram(use_lower_index(swings, rec["result"]["rom_deg"], u), hi, m)
    return exact, widened, n, other
