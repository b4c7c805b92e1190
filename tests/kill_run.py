"""A command killed part way, as a person's Ctrl-C or a machine's crash would: started in a
session of its own, SIGKILLed (its whole process group) once ``written()`` lists ``count``
records; the tests then run it again and compare with an uninterrupted run."""
from __future__ import annotations

import os
import signal
import subprocess
import time


def kill_after(command, written, count: int, deadline_s: float, poll_s: float = 0.01, **popen) -> int:
    """Run ``command``, SIGKILL its process group as soon as ``len(written()) >= count``, and
    return its exit status (negative: the signal). Fails if the run ends first or the records
    take longer than ``deadline_s``."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                            **popen)
    deadline = time.monotonic() + deadline_s
    while len(written()) < count:
        assert proc.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(poll_s)
    os.killpg(proc.pid, signal.SIGKILL)
    return proc.wait(timeout=60)
