"""Study configuration from TOML files into frozen, validated dataclasses.

:func:`from_table` fills any (nested) frozen dataclass from a TOML table whose keys mirror
the field names, ``[design.load] force_n = 100`` for ``ReproduceConfig.design.load.force_n``.
Fields left out keep their defaults (the paper's). Every error names the full dotted key:

* an unknown key (a typo never silently becomes a default), with the valid keys listed;
* a value of the wrong type (a string for a number, a float for a whole number, a bool
  where a number is expected, a scalar where a table is expected);
* a value the dataclass itself refuses: its ``__post_init__`` raises (``DesignError`` for
  the design data) naming the field, and the message surfaces with the dotted key prefixed.

Types understood: bool, int, float (TOML integers are accepted for floats), str, Literal,
tuple[T, ...] (a TOML array), Optional/unions of those, and nested dataclasses (tables).
TOML has no null, so an optional field is set to None by the string ``"none"``
(``ground_mm = "none"``: the ground link free).
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

from formulation.design import Design
from formulation.problem import MAX_POINTS

from .validate import MAX_SEED, MAX_SEEDS


class ConfigError(ValueError):
    """A configuration file or value is invalid; the message names the dotted key."""


def _describe(value) -> str:
    return f"{value!r} ({type(value).__name__})"


def _join(prefix: str, key) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else str(key)


def _coerce(value, tp, key: str, base=None):
    """``value`` from TOML as type ``tp``, or ConfigError naming ``key``. ``base`` is the
    default a nested dataclass's table is applied to."""
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{key} = {_describe(value)}: expected a table of "
                              f"{tp.__name__} fields ([{key}])")
        return from_table(tp, value, key, base=base if isinstance(base, tp) else None)
    if origin is typing.Literal:
        allowed = typing.get_args(tp)
        if value not in allowed or isinstance(value, bool) != any(isinstance(a, bool) for a in allowed):
            raise ConfigError(f"{key} = {_describe(value)}: expected one of {list(allowed)}")
        return value
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        # TOML has no null: the string "none" stands for None in an optional field
        if type(None) in options and (value is None or (isinstance(value, str) and value.lower() == "none")):
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(value, option, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if len(errors) == 1 else f"{key} = {_describe(value)}: "
                          f"matches none of {[getattr(o, '__name__', str(o)) for o in options]}")
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{key} = {_describe(value)}: expected an array")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], _join(key, i)) for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{key} = {value!r}: expected an array of {len(args)} values")
        return tuple(_coerce(v, a, _join(key, i)) for i, (v, a) in enumerate(zip(value, args)))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {_describe(value)}: expected true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} = {_describe(value)}: expected a whole number")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key} = {_describe(value)}: expected a number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {_describe(value)}: expected a string")
        return value
    if tp is Path:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {_describe(value)}: expected a path string")
        return Path(value)
    raise TypeError(f"{key}: configuration type {tp!r} is not supported by studies.config")


def _field_of_message(cls, message: str) -> str | None:
    """The field a dataclass's own validation error names (``Owner.field = ...``)."""
    for f in dataclasses.fields(cls):
        if f"{cls.__name__}.{f.name}" in message or message.startswith(f"{f.name} "):
            return f.name
    return None


def _field_default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def from_table(cls, table: dict, prefix: str = "", base=None):
    """An instance of dataclass ``cls`` from the TOML ``table`` (a dict).

    Keys left out keep ``base``'s values when given, else the field defaults; a nested
    table is applied to the enclosing default (so ``[design.lengths] ground_m = 0.3`` keeps
    the paper's other three lengths). ``prefix`` is the dotted key of ``table`` in the file,
    used in error messages.
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{prefix or 'configuration'}: expected a table, got {_describe(table)}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    unknown = [k for k in table if k not in names]
    if unknown:
        where = f"[{prefix}]" if prefix else "the top level"
        raise ConfigError(f"{_join(prefix, unknown[0])}: unknown key; valid keys in {where} "
                          f"({cls.__name__}): {', '.join(names)}")
    defaults = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for k, v in table.items():
        nested_base = None
        if dataclasses.is_dataclass(hints[k]):
            nested_base = getattr(base, k) if base is not None else _field_default(defaults[k])
        kwargs[k] = _coerce(v, hints[k], _join(prefix, k), nested_base)
    try:
        return dataclasses.replace(base, **kwargs) if base is not None else cls(**kwargs)
    except (ValueError, TypeError) as exc:  # the dataclass's own validation (DesignError, ...)
        name = _field_of_message(cls, str(exc))
        key = _join(prefix, name) if name else (prefix or cls.__name__)
        if key == name and str(exc).startswith((f"{name} ", f"{name}:")):
            raise ConfigError(str(exc)) from exc  # the message names the top-level key already
        raise ConfigError(f"{key}: {exc}") from exc


def load_toml(path) -> dict:
    """Read a TOML file; a missing, unreadable, non-regular (a directory, a FIFO that would
    block) or malformed file is a ConfigError naming it."""
    path = Path(path)
    try:
        if path.exists() and not path.is_file():
            kind = "a directory" if path.is_dir() else "not a regular file"
            raise ConfigError(f"config file {str(path)!r}: is {kind}; expected a TOML file")
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r}: invalid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r}: not UTF-8 text ({exc.reason} at byte {exc.start}); "
                          "expected a TOML file") from None
    except OSError as exc:  # a directory, no permission, an I/O error
        raise ConfigError(f"config file {str(path)!r}: cannot be read ({exc.strerror or type(exc).__name__}); "
                          "expected a readable TOML file") from None


def load_config(cls, path=None):
    """``cls`` filled from the TOML file at ``path``; the defaults when ``path`` is None."""
    if path is None:
        return cls()
    try:
        return from_table(cls, load_toml(path))
    except ConfigError as exc:
        if str(exc).startswith("config file"):
            raise
        raise ConfigError(f"config file {str(path)!r}: {exc}") from None


def to_dict(obj) -> dict:
    """A configuration dataclass as plain JSON-ready data (tuples become lists)."""
    def plain(v):
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, Path):
            return str(v)
        return v
    return plain(dataclasses.asdict(obj))


def _whole(owner: str, name: str, value, minimum: int, maximum: int, why: str = "") -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        note = f" ({why})" if why else ""
        raise ConfigError(f"{owner}.{name} = {value!r}: expected a whole number >= {minimum} and "
                          f"<= {maximum}{note}")


# ReproduceConfig's counts (docs/COMMANDS.md, "Limits"): the figure grid is also the grid of the
# nlp_vs_de section's NLP, so it has the NLP's maximum; the comparison grid is numpy only,
# up to the 0.01 deg verification grid; frames are rendered one by one (about 0.1 s each).
MAX_COMPARISON_POINTS = 36_000
MAX_ANIMATION_FRAMES = 720
MAX_ANIMATION_FPS = 100  # GIF frame delays are in 10 ms steps
MAX_DPI = 600
MAX_SNAPSHOTS = 36


@dataclass(frozen=True)
class ReproduceConfig:
    """Settings of ``ankle-design reproduce``; the defaults reproduce the paper.

    ``points`` is the crank grid of every cycle figure and of the headline numbers;
    ``comparison_points`` the (finer) grid of the cycle maxima compared with the paper's
    numbers (:mod:`studies.paper.comparison`). With ``quick`` the ``quick_*`` values replace
    ``points``, ``comparison_points``, ``animation_frames`` and ``seeds`` (for tests).
    ``seeds`` are for the stochastic sections (the DE comparison). The transmission-angle
    limits are the ones drawn in its figure. ``design`` is the device analysed (``reproduce``
    refuses one that is not a crank-rocker before it starts).

    Valid counts: ``points``, ``quick_points`` in 4..3600 (formulation.problem.MAX_POINTS:
    the nlp_vs_de section builds the NLP on this grid); ``comparison_points`` and
    ``quick_comparison_points`` in 4..36 000 (the 0.01 deg verification grid);
    ``animation_frames`` in 2..720; ``animation_fps`` in 1..100; ``dpi`` in 10..600;
    ``seeds`` 1..100 whole numbers in 0..2**32 - 1; at most 36 finite snapshot angles.
    ``jobs`` and ``scheduler`` say where the studies that the job starts ahead of their
    sections run (nlp_vs_de, robustness, classical; :class:`studies.engine.Executor`;
    ``jobs`` None: the number of cores, one process under ``quick``); they change no number.
    """

    out_dir: str = "results"
    quick: bool = False
    points: int = 360
    quick_points: int = 72
    comparison_points: int = 3600
    quick_comparison_points: int = 360
    snapshot_crank_deg: tuple[float, ...] = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
    animation_frames: int = 72
    quick_animation_frames: int = 12
    animation_fps: int = 12
    seeds: tuple[int, ...] = tuple(range(10))
    quick_seeds: tuple[int, ...] = (0, 1)
    transmission_min_deg: float = 30.0
    transmission_max_deg: float = 150.0
    dpi: int = 150
    compile_pdf: bool = True
    design: Design = field(default_factory=Design)
    jobs: int | None = None
    scheduler: str | None = None

    def __post_init__(self):
        owner = type(self).__name__
        from .engine.executor import Executor

        try:
            Executor.of(self.jobs, self.scheduler)
        except ValueError as exc:
            raise ConfigError(f"{owner}: {exc}".replace("--jobs", "jobs").replace("--scheduler", "scheduler")) from None
        if not isinstance(self.out_dir, str) or not self.out_dir:
            raise ConfigError(f"{owner}.out_dir = {self.out_dir!r}: expected a non-empty path")
        for name, minimum, maximum, why in (
                ("points", 4, MAX_POINTS, "the NLP grid of nlp_vs_de"),
                ("quick_points", 4, MAX_POINTS, "the NLP grid of nlp_vs_de"),
                ("comparison_points", 4, MAX_COMPARISON_POINTS, "at most the 0.01 deg grid"),
                ("quick_comparison_points", 4, MAX_COMPARISON_POINTS, "at most the 0.01 deg grid"),
                ("animation_frames", 2, MAX_ANIMATION_FRAMES, ""),
                ("quick_animation_frames", 2, MAX_ANIMATION_FRAMES, ""),
                ("animation_fps", 1, MAX_ANIMATION_FPS, ""), ("dpi", 10, MAX_DPI, "")):
            _whole(owner, name, getattr(self, name), minimum, maximum, why)
        for name in ("seeds", "quick_seeds"):
            seeds = getattr(self, name)
            if (not isinstance(seeds, tuple) or not 1 <= len(seeds) <= MAX_SEEDS
                    or any(isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED for s in seeds)):
                raise ConfigError(f"{owner}.{name} = {seeds!r}: expected 1..{MAX_SEEDS} whole numbers "
                                  f"in 0..{MAX_SEED}")
        angles = self.snapshot_crank_deg
        if (not isinstance(angles, tuple) or not 1 <= len(angles) <= MAX_SNAPSHOTS
                or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
                           for a in angles)):
            raise ConfigError(f"{owner}.snapshot_crank_deg = {angles!r}: "
                              f"expected 1..{MAX_SNAPSHOTS} finite angles, deg")
        lo, hi = self.transmission_min_deg, self.transmission_max_deg
        if not 0.0 <= lo < 90.0:
            raise ConfigError(f"{owner}.transmission_min_deg = {lo!r}: expected 0 <= min < 90 deg")
        if not 90.0 < hi <= 180.0:
            raise ConfigError(f"{owner}.transmission_max_deg = {hi!r}: expected 90 < max <= 180 deg")
        if not isinstance(self.design, Design):
            raise ConfigError(f"{owner}.design = {self.design!r}: expected a Design")

    @property
    def grid_points(self) -> int:
        return self.quick_points if self.quick else self.points

    @property
    def study_jobs(self) -> int | None:
        """The processes of the studies started ahead (None: the number of cores)."""
        return (1 if self.quick else None) if self.jobs is None else self.jobs

    @property
    def comparison_grid_points(self) -> int:
        return self.quick_comparison_points if self.quick else self.comparison_points

    @property
    def frames(self) -> int:
        return self.quick_animation_frames if self.quick else self.animation_frames

    @property
    def active_seeds(self) -> tuple[int, ...]:
        return self.quick_seeds if self.quick else self.seeds
