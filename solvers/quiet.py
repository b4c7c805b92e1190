"""Silence what a solver writes to stdout (qpOASES prints its banner and "Premature
homotopy termination" notices to the C stdout even at ``printLevel: none``; CasADi prints a
failed QP's inputs through Python's ``sys.stdout``), so ``--json`` output and study logs
stay clean. Both are redirected: the file descriptor itself, with C's stdio buffer flushed
before it is restored, and ``sys.stdout``."""
from __future__ import annotations

import ctypes
import io
import os
import sys
from contextlib import contextmanager, redirect_stdout

try:
    _libc = ctypes.CDLL(None)
except OSError:  # pragma: no cover - a platform without a C library to load by name
    _libc = None


def _flush_c() -> None:
    if _libc is not None:
        _libc.fflush(None)


@contextmanager
def c_stdout_silenced():
    """Within the block, writes to file descriptor 1 go to /dev/null."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (e.g. captured): nothing to guard
        fd = 1
    sys.stdout.flush()
    _flush_c()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        with redirect_stdout(io.StringIO()):
            yield
    finally:
        _flush_c()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
