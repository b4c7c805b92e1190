"""Silence C code that writes to the process's stdout (qpOASES prints its banner and
"Premature homotopy termination" notices there even at ``printLevel: none``), so ``--json``
output and study logs stay clean. The file descriptor itself is redirected, and C's stdio
buffer flushed before it is restored, so nothing printed inside leaks out later."""
from __future__ import annotations

import ctypes
import os
import sys
from contextlib import contextmanager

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
        yield
    finally:
        _flush_c()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
