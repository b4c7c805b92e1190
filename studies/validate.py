"""Checks of command-line input shared by every subcommand, run before any work starts.

* :func:`finite_float`: the argparse ``type`` of every float option; argparse's own
  ``float`` accepts ``nan`` and ``inf``, this refuses them naming the option.
* :func:`check_count` and :func:`check_range`: a count (``--points``, ``--starts``,
  ``--seeds``) or a number in the option's own unit, against the documented limits; the
  message names the option, its value and the valid range.
* :func:`naming`: a data-layer error (``DesignError``, ``ConfigError``) raised while an
  option is turned into a dataclass, prefixed with the option's name.
* :func:`prepare_out_dir`: the one place every writing command (``reproduce``,
  ``compare``) checks and creates its output directory: after all other validation, and a
  failed creation leaves nothing behind.

Limits on counts (the physical ranges live with the data, formulation.design and
formulation.problem). Measured on the project's 2-core machine (BENCHMARKS.md, "Limits: the largest inputs"):

* ``analyze --points`` <= :data:`MAX_ANALYZE_POINTS` (360 000, 0.001 deg steps):
  about 2 s and 0.3 GB with ``--json`` (which prints 20 MB);
* NLP grids (``optimize --points``, ``compare --points``, ``reproduce --points``) <=
  formulation.problem.MAX_POINTS (3600): about 0.2 s and 0.2 GB to build, about 0.5 s per
  IPOPT start;
* IPOPT starts <= :data:`MAX_STARTS` (100): at 3600 points about 1 min of IPOPT;
* seeds (``compare --seeds``, the seeds lists of the study configs) at most
  :data:`MAX_SEEDS` (100) of them, each in 0..:data:`MAX_SEED` (2**32 - 1, numpy's legacy
  seed range, so a seed means the same to every generator).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from pathlib import Path

from formulation.design import MAX_LOAD_ARM_M, MAX_LOAD_FORCE_N

MAX_ANALYZE_POINTS = 360_000
MAX_STARTS = 100
MAX_SEEDS = 100
MAX_SEED = 2**32 - 1


class UsageError(ValueError):
    """Bad command-line input: exit code 2."""


class FieldError(ValueError):
    """A config's refusal of one field: the message names the field (the Python API's
    words); ``option_message``, with ``{option}`` for the option's name, says it as the
    command line reads it, when the two differ (an option of many values names the one
    refused). :mod:`studies.command` shows that one for an option given."""

    def __init__(self, message: str, field: str, option_message: str | None = None):
        super().__init__(message)
        self.field = field
        self.option_message = option_message

    def for_option(self, option: str) -> str | None:
        return None if self.option_message is None else self.option_message.replace("{option}", option)


def finite_float(text: str) -> float:
    """argparse ``type``: a float that is finite (argparse names the option on error)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number")
    return value


def check_count(option: str, value, lo: int, hi: int, why: str = "") -> int:
    """``value`` a whole number in ``lo..hi``, else UsageError naming ``option``."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        note = f" ({why})" if why else ""
        raise UsageError(f"{option} = {value!r}: expected a whole number in {lo}..{hi}{note}")
    return value


def check_range(option: str, value, lo: float, hi: float, unit: str, lo_open: bool = False,
                why: str = "") -> float:
    """``value`` finite and in [lo, hi] (``(lo, hi]`` with ``lo_open``), else UsageError."""
    ok = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
          and (lo < value if lo_open else lo <= value) and value <= hi)
    if not ok:
        note = f" ({why})" if why else ""
        raise UsageError(f"{option} = {value!r} {unit}: expected a finite number in "
                         f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}{note}")
    return value


def check_load(force_n=None, arm_mm=None) -> None:
    """``--load`` (N) and ``--load-arm`` (mm) against ExternalLoad's physical ranges; None
    is an option not given."""
    if force_n is not None:
        check_range("--load", force_n, 0.0, MAX_LOAD_FORCE_N, "N", lo_open=True,
                    why="ExternalLoad.force_n, formulation.design.MAX_LOAD_FORCE_N")
    if arm_mm is not None:
        check_range("--load-arm", arm_mm, 0.0, 1000 * MAX_LOAD_ARM_M, "mm", lo_open=True,
                    why="ExternalLoad.arm_m, along the rocker from O4")


def check_time_ratio(option: str, values) -> tuple:
    """Time ratios Q (one, or the pair LO HI of a bounds option) each in [1, 5]
    (formulation.time_ratio.MAX_TIME_RATIO) and a pair in order, else UsageError naming
    ``option`` and its values."""
    from formulation.time_ratio import MAX_TIME_RATIO

    values = tuple(float(v) for v in values)
    text = " ".join(f"{v:g}" for v in values)
    if not all(1.0 <= v <= MAX_TIME_RATIO for v in values):
        raise UsageError(f"{option} = {text}: expected a time ratio in [1, {MAX_TIME_RATIO:g}] (the slow stroke's "
                         "time over the fast one's, >= 1 by definition)" + (", each of LO and HI" if len(values) > 1
                                                                            else ""))
    if len(values) == 2 and values[0] > values[1]:
        raise UsageError(f"{option} = {text}: expected LO <= HI")
    return values


@contextlib.contextmanager
def naming(option: str):
    """Re-raise a ValueError from the data layer (it names the field) as a UsageError that
    also names the command-line option."""
    try:
        yield
    except UsageError:
        raise
    except ValueError as exc:
        raise UsageError(f"{option}: {exc}") from None


def _refuse(option: str, path: Path, what: str):
    raise UsageError(f"{option} = {str(path)!r}: {what}; expected a directory that can be created "
                     "and written")


def _first_missing(path: Path, option: str) -> Path | None:
    """The outermost component of ``path`` that does not exist (None when it exists);
    UsageError when an existing component is not a directory."""
    missing = None
    for p in [path, *path.parents]:
        if p.exists():
            if not p.is_dir():
                _refuse(option, path, "is not a directory" if p == path
                        else f"its parent {str(p)!r} is not a directory")
            return missing
        if p.is_symlink():  # a dangling symbolic link: mkdir would fail on it
            _refuse(option, path, f"{str(p)!r} is a dangling symbolic link")
        missing = p
    return missing


def prepare_out_dir(path, option: str = "--out") -> Path:
    """Check and create the output directory ``path``; UsageError (naming ``option``) when it
    exists and is not a directory, when a component of it is a file, or when it cannot be
    created or written. A failed creation removes the directories it made. Call it after
    every other check of the input, just before the work starts."""
    path = Path(path)
    missing = _first_missing(path, option)
    created: list[Path] = []
    try:
        if missing is not None:
            chain = [path, *path.parents]
            for p in reversed(chain[:chain.index(missing) + 1]):
                p.mkdir()
                created.append(p)
        fd, probe = tempfile.mkstemp(prefix=".ankle-design-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        for p in reversed(created):
            with contextlib.suppress(OSError):
                p.rmdir()
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{option} = {str(path)!r}: cannot create or write the directory ({reason}); "
                         "expected a directory that can be created and written") from None
    return path
