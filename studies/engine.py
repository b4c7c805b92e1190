"""One engine for every study: records, resume, progress and the executor.

A study is a module (``studies.compare``, ``studies.robustness``) that owns only what is
its own:

* a frozen config dataclass;
* ``plan(config) -> list[case]``: hashable, picklable cases, each with a ``name`` usable
  as a file name and unique within the plan;
* ``settings_key(config) -> str``: a digest of everything a case's result depends on
  besides the case itself (not the settings that only pick cases or say where they run);
* ``solve_case(case, config, cache) -> dict``: the case's JSON-ready result. ``cache`` is a
  dict that lives as long as the process (one per worker), where a study keeps what is
  expensive to make, a built CasADi ``nlpsol``, keyed by its structure: it is made once per
  worker process and reused for all the cases that process runs, and never pickled;
* ``aggregate(records, config)`` and ``write_outputs(records, config, out_dir)``, pure
  over the records.

The engine owns the rest. :func:`run` writes one JSON record per case,
``<out>/records/<case name>.json``, atomically (:mod:`studies.atomic`), as each case
finishes: the case, the study's config, the result, ``status`` (``ok`` or ``error``, with
the exception and its traceback when ``solve_case`` raised), the wall time, the package
versions and the code version (:mod:`studies.provenance`). A rerun skips a case whose
record is ``ok`` with the same settings key and code version; a missing, corrupt or
partial record, an ``error`` record, or one made with other settings or code is run again
and never counted. Records are written by the process that called :func:`run` (workers
return them), so a cluster's workers need no shared file system.

A study whose config is large (a cohort's patients, which its plan cuts into the cases)
defines ``case_config(config)``: the part of the config that ``solve_case`` needs, the one
sent to the workers and kept in each record (default: the whole config). A study of many
cases can leave its records on disk (``keep_records=False``): the outcome then lists no
records and :func:`iter_records` reads them back one at a time, in plan order, so that the
caller's memory does not grow with the number of cases.

A study may also define ``case_cost(case, config) -> float``, a rough estimate of a case's
seconds: the cases then go to the workers longest first, in chunks of about the same cost
(:func:`cost_chunks`), so that no long case is left to run alone at the end. It orders
the work only; a record does not depend on it. :func:`run_many` runs several studies on one
executor (one pool, their cases balanced together), as ``ankle-design reproduce`` does.

Executors (:class:`Executor`): ``serial`` (in this process), a local process pool
(``jobs`` > 1, spawned processes), or Dask distributed (``scheduler="tcp://host:8786"``,
the ``cluster`` extra), all through ``concurrent.futures``. A case's record does not depend
on which ran it, wall times aside.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import importlib
import json
import multiprocessing
import os
import sys
import threading
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from .atomic import remove_partial_files, write_text
from .provenance import code_version, versions
from .report import jsonable

RECORDS_DIR = "records"
#: Record fields that differ between two runs of the same case (top level and in the
#: result): not part of what the case found.
VOLATILE_FIELDS = ("wall_time_s", "versions", "worker")

_CACHES: dict[str, dict] = {}  # per process: study module -> its cache
#: Cases go to the workers in chunks, about this many chunks per worker (so the work stays
#: balanced) and at most MAX_CHUNK cases each (so a kill loses little): one task per case
#: costs more per case than the cheapest cases themselves (BENCHMARKS.md, "Study engine").
CHUNKS_PER_WORKER = 8
MAX_CHUNK = 32


class ExecutorError(ValueError):
    """The executor asked for cannot be had (Dask not installed, scheduler unreachable)."""


@dataclass(frozen=True)
class Executor:
    """Where cases run: ``jobs`` local processes (1: this process) or a Dask scheduler."""

    jobs: int = 1
    scheduler: str | None = None
    connect_timeout_s: float = 10.0

    def __post_init__(self):
        if isinstance(self.jobs, bool) or not isinstance(self.jobs, int) or not 1 <= self.jobs <= 256:
            raise ValueError(f"--jobs = {self.jobs!r}: expected a whole number of processes in 1..256")
        if self.scheduler is not None and (not isinstance(self.scheduler, str) or not self.scheduler.strip()):
            raise ValueError(f"--scheduler = {self.scheduler!r}: expected an address such as tcp://host:8786")

    @classmethod
    def of(cls, jobs: int | None, scheduler: str | None) -> "Executor":
        """The executor of a study config's ``jobs`` (None: the number of cores) and
        ``scheduler``; raises ValueError naming a bad one."""
        return cls(jobs=default_jobs() if jobs is None else jobs, scheduler=scheduler)

    @property
    def kind(self) -> str:
        return "dask" if self.scheduler else "processes" if self.jobs > 1 else "serial"

    def describe(self) -> str:
        return {"dask": f"Dask scheduler {self.scheduler}", "processes": f"{self.jobs} local processes",
                "serial": "this process"}[self.kind]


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
    from .validate import finite_float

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
    from .validate import check_range

    if getattr(args, "scheduler", None) is not None:
        check_range("--scheduler-timeout", args.scheduler_timeout, 0.0, 3600.0, "s", lo_open=True)
        connect(args.scheduler, args.scheduler_timeout).close()


# --- one case ------------------------------------------------------------------------------------

def execute_case(study: str, case, config) -> dict:
    """Solve one case in this process; returns its record without the run-level fields.
    An exception becomes an ``error`` record with its traceback, never a crash."""
    module = importlib.import_module(study)
    cache = _CACHES.setdefault(study, {})
    t0 = time.perf_counter()
    try:
        body = {"status": "ok", "error": None, "traceback": None,
                "result": module.solve_case(case, config, cache)}
    except Exception as exc:  # a crashed case is data for the report, not the end of the study
        body = {"status": "error", "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(), "result": None}
    return {"case": dataclasses.asdict(case), "name": case.name, **body,
            "wall_time_s": time.perf_counter() - t0, "worker": os.getpid()}


def execute_cases(study: str, cases: Sequence, config) -> list[dict]:
    """:func:`execute_case` for each of ``cases``, in one task."""
    return [execute_case(study, case, config) for case in cases]


def chunks(cases: Sequence, workers: int) -> list[list]:
    """``cases`` cut into consecutive chunks for ``workers`` workers."""
    size = max(1, min(MAX_CHUNK, -(-len(cases) // (CHUNKS_PER_WORKER * max(1, workers)))))
    return [list(cases[i:i + size]) for i in range(0, len(cases), size)]


#: With case costs, a chunk holds about 1 / (COST_CHUNKS_PER_WORKER * workers) of the whole
#: work: the long cases go alone, the short ones together (few tasks), the last ones small.
COST_CHUNKS_PER_WORKER = 64


def cost_chunks(items: Sequence, costs: Sequence[float], workers: int) -> list[list]:
    """``items`` longest first (the estimated ``costs``; ties in the given order), cut into
    consecutive chunks of about the same cost and at most :data:`MAX_CHUNK` items: handed
    out in this order, the work ends about together on every worker (longest processing
    time first)."""
    order = sorted(range(len(items)), key=lambda i: -float(costs[i]))
    target = sum(float(c) for c in costs) / (COST_CHUNKS_PER_WORKER * max(1, workers))
    out, chunk, load = [], [], 0.0
    for i in order:
        if chunk and (load + float(costs[i]) > target or len(chunk) >= MAX_CHUNK):
            out.append(chunk)
            chunk, load = [], 0.0
        chunk.append(items[i])
        load += float(costs[i])
    if chunk:
        out.append(chunk)
    return out


def process_cache(name: str) -> dict:
    """A dict that lives as long as this process, shared by every study that asks for it
    by ``name`` (the IPOPT solvers that compare and robustness both build)."""
    return _CACHES.setdefault(name, {})


# --- records -------------------------------------------------------------------------------------

def record_path(out_dir: Path, case) -> Path:
    return Path(out_dir) / RECORDS_DIR / f"{case.name}.json"


def load_record(path: Path) -> dict | None:
    """A record, or None when it is missing, cut off or not a record."""
    try:
        record = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def is_finished(record: dict | None, case, settings: str, code: str) -> bool:
    """Whether ``record`` is this very case's (its name and every field of it), finished,
    with these settings and this code."""
    return (bool(record) and record.get("status") == "ok" and record.get("name") == case.name
            and record.get("case") == json.loads(json.dumps(jsonable(dataclasses.asdict(case))))
            and record.get("settings_key") == settings and record.get("code_version") == code)


def _volatile(key: str) -> bool:
    return key in VOLATILE_FIELDS or key.endswith("_time_s")


def comparable(record: dict) -> dict:
    """The record without the fields that differ between runs of the same case: its times
    (every ``*_time_s`` at any depth: the record's, the result's, a presolve's inside the
    result's extra), the versions and the worker's process id."""
    if isinstance(record, dict):
        return {k: comparable(v) for k, v in record.items() if not _volatile(k)}
    if isinstance(record, list):
        return [comparable(v) for v in record]
    return record


def case_config(module, config):
    """What of ``config`` goes to the workers and into the records (module docstring)."""
    hook = getattr(module, "case_config", None)
    return config if hook is None else hook(config)


def _complete(partial: dict, study: str, config, settings: str, code: str) -> dict:
    return {"study": study, **partial, "settings_key": settings, "code_version": code,
            "config": dataclasses.asdict(config), "versions": versions()}


def _write(out_dir: Path, case, record: dict) -> dict:
    """Write the record; returns it as a rerun will read it back (JSON types: lists, None
    for a non-finite number), so fresh and reused records compare equal."""
    text = json.dumps(jsonable(record), indent=1, allow_nan=False)
    write_text(record_path(out_dir, case), text + "\n")
    return json.loads(text)


# --- the run -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Outcome:
    """What :func:`run` did: every planned case's record in plan order (none when the run
    left them on disk, ``keep_records=False``: :func:`iter_records`), and the counts."""

    records: list
    ran: int
    reused: int
    wall_time_s: float


def iter_records(out_dir, cases: Sequence):
    """The records of ``cases`` read back from ``out_dir`` one at a time, in the given
    order (a missing or unreadable record gives None)."""
    for case in cases:
        yield load_record(record_path(out_dir, case))


def _pool(executor: Executor, n_cases: int):
    """(client or None, a concurrent.futures executor, its number of workers)."""
    if executor.kind == "dask":
        client = connect(executor.scheduler, executor.connect_timeout_s)
        return client, client.get_executor(pure=False), max(1, sum(client.nthreads().values()))
    workers = min(executor.jobs, n_cases)
    return None, concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn")), workers


def run(study: str, config, out_dir, executor: Executor | None = None, progress: bool = False,
        keep_records: bool = True) -> Outcome:
    """Run every case of ``study``'s plan that has no finished record in ``out_dir``.

    ``study`` is the module's import name. Records are written here, as cases finish, so
    an interrupted run keeps every finished case. ``progress`` shows a tqdm bar on stderr
    (only on a terminal). ``keep_records=False``: the outcome lists no records (read them
    with :func:`iter_records`), and this process holds none of them.
    """
    outcome = run_many([(study, config, out_dir)], executor, progress=progress, keep_records=keep_records)[0]
    if isinstance(outcome, BaseException):
        raise outcome
    return outcome


@dataclass
class _Run:
    """One study of :func:`run_many` between its plan and its outcome."""

    study: str
    module: object
    config: object
    out_dir: Path
    cases: list
    settings: str
    code: str
    records: dict
    todo: list
    t0: float
    done: float = 0.0
    keep: bool = True


def _start(study: str, config, out_dir, keep_records: bool = True) -> _Run:
    module = importlib.import_module(study)
    out_dir = Path(out_dir)
    (out_dir / RECORDS_DIR).mkdir(parents=True, exist_ok=True)
    remove_partial_files(out_dir / RECORDS_DIR)
    cases = module.plan(config)
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"{study}.plan: case names repeat")
    settings, code = module.settings_key(config), code_version()
    t0 = time.perf_counter()
    records, todo = {}, []
    for case in cases:
        previous = load_record(record_path(out_dir, case))
        if is_finished(previous, case, settings, code):
            records[case.name] = previous if keep_records else None
        else:
            todo.append(case)
    return _Run(study, module, case_config(module, config), out_dir, cases, settings, code, records, todo, t0,
                keep=keep_records)


def _tasks(runs: Sequence[_Run], workers: int) -> list[tuple[int, list]]:
    """(run index, cases) per task: longest first in cost chunks when every study with work
    estimates its cases' costs (:func:`cost_chunks`), else each study's cases in
    consecutive :func:`chunks`, in plan order."""
    busy = [(k, r) for k, r in enumerate(runs) if r.todo]
    if busy and all(hasattr(r.module, "case_cost") for _, r in busy):
        items = [(k, case) for k, r in busy for case in r.todo]
        costs = [runs[k].module.case_cost(case, runs[k].config) for k, case in items]
        out = []
        for chunk in cost_chunks(items, costs, workers):
            by_run: dict[int, list] = {}
            for k, case in chunk:
                by_run.setdefault(k, []).append(case)
            out += list(by_run.items())
        return out
    return [(k, chunk) for k, r in busy for chunk in chunks(r.todo, workers)]


def run_many(studies: Sequence[tuple], executor: Executor | None = None, progress: bool = False,
             keep_records: bool = True) -> list:
    """:func:`run` for several ``(study, config, out_dir)`` on one executor: one pool for
    all, their cases balanced together (longest first when the studies estimate costs). A
    study that cannot start (its plan raises) does not stop the others: its entry in the
    returned list is that exception, the others' their :class:`Outcome`."""
    return submit_many(studies, executor, progress, keep_records).outcomes()


class Batch:
    """Studies whose cases run on one executor while the caller does other work
    (:func:`submit_many`); each record is written as its case finishes, by the thread that
    collects the results (the executor's), and :meth:`outcomes` waits for them all."""

    def __init__(self, runs: list, executor: Executor, progress: bool):
        self.runs = runs
        self._live = [r for r in runs if isinstance(r, _Run)]
        self._reused = [len(r.records) if isinstance(r, _Run) else 0 for r in runs]
        self._errors: list[BaseException] = []
        self._futures: list = []
        self._client = self._pool = None
        self._closed = False
        self._lock = threading.Lock()
        self._pending = 0
        self._collected = threading.Event()  # every submitted task's results written
        live = self._live
        self._bar = tqdm(total=sum(len(r.cases) for r in live), initial=sum(len(r.records) for r in live),
                         desc=live[0].study.rsplit(".", 1)[-1] if len(live) == 1 else "studies", unit="case",
                         disable=True if not progress or not live else None, file=sys.stderr,
                         dynamic_ncols=True)
        n_todo = sum(len(r.todo) for r in live)
        try:
            if executor.kind == "serial" or n_todo <= 1 and executor.kind != "dask":
                for run in live:  # here and now
                    for case in run.todo:
                        self._finish(run, case, execute_case(run.study, case, run.config))
            elif n_todo:
                self._client, self._pool, workers = _pool(executor, n_todo)
                tasks = _tasks(live, workers)
                self._pending = len(tasks)
                for k, cases in tasks:
                    future = self._pool.submit(execute_cases, live[k].study, cases, live[k].config)
                    self._futures.append(future)
                    future.add_done_callback(lambda f, run=live[k], cases=cases: self._collect(run, cases, f))
        except BaseException:
            self.cancel()
            raise
        finally:
            if not self._futures:
                self._collected.set()

    def _finish(self, run: _Run, case, partial) -> None:
        record = _write(run.out_dir, case, _complete(partial, run.study, run.config, run.settings, run.code))
        run.records[case.name] = record if run.keep else None
        run.done = time.perf_counter()
        self._bar.update(1)

    def _collect(self, run: _Run, cases, future) -> None:
        # called once per task, done or cancelled (a future runs its callbacks after it
        # wakes its waiters, so outcomes() waits for this, not for the futures)
        try:
            if not future.cancelled():
                for case, partial in zip(cases, future.result()):
                    self._finish(run, case, partial)
        except BaseException as exc:  # raised by outcomes(), in the caller's thread
            self._errors.append(exc)
        finally:
            with self._lock:
                self._pending -= 1
                if self._pending <= 0:
                    self._collected.set()

    def cancel(self, wait: bool = False) -> None:
        """Drop the cases not yet started (the running ones finish); idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._pool is not None:
                if self._client is None:
                    self._pool.shutdown(wait=wait, cancel_futures=True)
                else:  # closing the client cancels what is still queued on the cluster
                    self._pool.shutdown(wait=False)
                    self._client.close()
        finally:
            self._bar.close()

    def outcomes(self) -> list:
        """Wait for every case; each study's :class:`Outcome` (or the exception that stopped
        it from starting), in the order given. Raises what a worker raised."""
        try:
            while not self._collected.wait(timeout=1.0):
                pass
        except BaseException:
            self.cancel(wait=True)
            raise
        self.cancel(wait=True)
        if self._errors:
            raise self._errors[0]
        out = []
        for run, n_reused in zip(self.runs, self._reused):
            if not isinstance(run, _Run):
                out.append(run)
                continue
            end = run.done if run.todo else time.perf_counter()
            out.append(Outcome(records=[run.records[c.name] for c in run.cases if c.name in run.records
                                        and run.keep],
                               ran=len(run.todo), reused=n_reused, wall_time_s=max(0.0, end - run.t0)))
        return out


def submit_many(studies: Sequence[tuple], executor: Executor | None = None, progress: bool = False,
                keep_records: bool = True) -> Batch:
    """Start :func:`run_many`'s work and return at once (a serial executor runs it here
    first): :meth:`Batch.outcomes` waits for the results, :meth:`Batch.cancel` drops what
    has not started."""
    runs: list = []
    for study, config, out_dir in studies:
        try:
            runs.append(_start(study, config, out_dir, keep_records))
        except Exception as exc:  # reported for this study alone
            runs.append(exc)
    return Batch(runs, executor or Executor(), progress)


def errors(records: Sequence[dict]) -> list[str]:
    """Names of the cases whose ``solve_case`` raised."""
    return [r["name"] for r in records if r.get("status") != "ok"]


def report_errors(command: str, names: Sequence[str], out_dir) -> int:
    """One line on stderr naming the cases that raised (at most five) and where their
    tracebacks are; the exit code (1 when any raised, else 0)."""
    if not names:
        return 0
    shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
    print(f"ankle-design {command}: error: {len(names)} case{'' if len(names) == 1 else 's'} raised ({shown}); "
          f"tracebacks in {Path(out_dir) / RECORDS_DIR}/", file=sys.stderr)
    return 1
