"""Where a study's cases run: this process, spawned local processes or a Dask cluster,
and the command-line options that choose it."""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
from dataclasses import dataclass


class ExecutorError(ValueError):
    """The executor asked for cannot be had (Dask not installed, scheduler unreachable)."""


@dataclass(frozen=True)
class Executor:
    """Where cases run: ``jobs`` local processes (1: this process) or a Dask scheduler.
    ``nice``: the local processes' niceness above this process's (0..19; POSIX only), for a
    caller that keeps working while they run (``reproduce``): it then keeps its own core, and
    the processes take the rest (the records do not depend on it)."""

    jobs: int = 1
    scheduler: str | None = None
    connect_timeout_s: float = 10.0
    nice: int = 0

    def __post_init__(self):
        if isinstance(self.jobs, bool) or not isinstance(self.jobs, int) or not 1 <= self.jobs <= 256:
            raise ValueError(f"--jobs = {self.jobs!r}: expected a whole number of processes in 1..256")
        if self.scheduler is not None and (not isinstance(self.scheduler, str) or not self.scheduler.strip()):
            raise ValueError(f"--scheduler = {self.scheduler!r}: expected an address such as tcp://host:8786")
        if isinstance(self.nice, bool) or not isinstance(self.nice, int) or not 0 <= self.nice <= 19:
            raise ValueError(f"Executor.nice = {self.nice!r}: expected a whole number in 0..19")

    @classmethod
    def of(cls, jobs: int | None, scheduler: str | None) -> "Executor":
        """The executor of a study config's ``jobs`` (None: the number of cores) and
        ``scheduler``; raises ValueError naming a bad one."""
        return cls(jobs=default_jobs() if jobs is None else jobs, scheduler=scheduler)

    @property
    def kind(self) -> str:
        return "dask" if self.scheduler else "processes" if self.jobs > 1 else "serial"

    def describe(self) -> str:
        processes = f"{self.jobs} local processes" + (f" (nice +{self.nice})" if self.nice else "")
        return {"dask": f"Dask scheduler {self.scheduler}", "processes": processes, "serial": "this process"}[self.kind]


class RunsOnExecutor:
    """For a study config with ``jobs`` and ``scheduler`` fields: :attr:`executor`, where its
    cases run (``jobs`` None: the number of cores). A config validates both in its
    ``__post_init__`` by reading it."""

    @property
    def executor(self) -> Executor:
        return Executor.of(self.jobs, self.scheduler)


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def connect(scheduler: str, timeout_s: float = 10.0):
    """A ``distributed.Client`` for ``scheduler``, or ExecutorError in one line."""
    try:
        from distributed import Client
    except ImportError:
        raise ExecutorError(f"--scheduler = {scheduler!r}: Dask distributed is not installed "
                            "(pip install 'ankle-rehab-design[cluster]')") from None
    try:
        return Client(scheduler, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ExecutorError(f"--scheduler = {scheduler!r}: cannot reach the Dask scheduler "
                            f"within {timeout_s:g} s ({reason})") from None


def add_executor_arguments(parser) -> None:
    """``--jobs K`` or ``--scheduler ADDRESS`` (one of them), and ``--scheduler-timeout``."""
    from ..validate import finite_float

    where = parser.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=None,
                       help="local processes, 1..256 (default: the number of cores)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run the cases on a Dask cluster, e.g. tcp://host:8786 (needs the 'cluster' extra: "
                       "pip install 'ankle-rehab-design[cluster]')")
    parser.add_argument("--scheduler-timeout", type=finite_float, default=10.0, metavar="S",
                        help="seconds to wait for the Dask scheduler to answer (default: %(default)s)")


def check_scheduler(args) -> None:
    """With ``--scheduler``: connect once, so that an unreachable scheduler or a missing Dask
    is one line before anything is written."""
    from ..validate import check_range

    if getattr(args, "scheduler", None) is not None:
        check_range("--scheduler-timeout", args.scheduler_timeout, 0.0, 3600.0, "s", lo_open=True)
        connect(args.scheduler, args.scheduler_timeout).close()


def open_pool(executor: Executor, n_cases: int):
    """(client or None, a concurrent.futures executor, its number of workers)."""
    if executor.kind == "dask":
        client = connect(executor.scheduler, executor.connect_timeout_s)
        return client, client.get_executor(pure=False), max(1, sum(client.nthreads().values()))
    workers = min(executor.jobs, n_cases)
    lower = executor.nice and hasattr(os, "nice")  # POSIX; elsewhere the workers keep this priority
    return None, concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
        initializer=os.nice if lower else None, initargs=(executor.nice,) if lower else ()), workers
