"""The run: each study's plan against its finished records, the cases still to do handed to
the executor, each record written as its case finishes, and the outcome."""
from __future__ import annotations

import importlib
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path


from solvers.atomic import remove_partial_files
from .provenance import code_version
from .balance import chunks, cost_chunks
from .executor import Executor, open_pool
from .records import RECORDS_DIR, complete_record, is_finished, load_record, record_path, write_record
from .worker import execute_case, execute_cases


@dataclass(frozen=True)
class Outcome:
    """What :func:`run` did: every planned case's record in plan order (none when the run
    left them on disk, ``keep_records=False``: :func:`iter_records`), the counts, the cases
    whose finished records were reused and those whose ``solve_case`` raised (names, in plan
    order), so that a caller need not read the records back to know either."""

    records: list
    ran: int
    reused: int
    wall_time_s: float
    reused_names: tuple = ()
    failed: tuple = ()

    def headline(self, command: str, executor: Executor, wall_time_s: float, out_dir) -> str:
        """The line a study command prints first: its cases, how many ran and were reused,
        where and how long, and where the outputs went."""
        return (f"{command}: {len(self.records)} cases ({self.ran} run, {self.reused} reused) on "
                f"{executor.describe()} in {wall_time_s:.1f} s -> {out_dir}/")


def case_config(module, config):
    """What of ``config`` goes to the workers and into the records (:mod:`studies.engine`)."""
    hook = getattr(module, "case_config", None)
    return config if hook is None else hook(config)


def run(study: str, config, out_dir=None, executor: Executor | None = None, progress: bool = False,
        keep_records: bool = True) -> Outcome:
    """Run every case of ``study``'s plan that has no finished record in ``out_dir``.

    ``study`` is the module's import name. Records are written here, as cases finish, so
    an interrupted run keeps every finished case. ``out_dir=None``: every case is run and
    its record made as it would be written, but nothing is written (nothing to resume); on
    the serial executor a case that raises then raises here, as the study's own code would.
    ``progress`` shows a tqdm bar on stderr (only on a terminal). ``keep_records=False``:
    the outcome lists no records (read them with :func:`iter_records`), and this process
    holds none of them.
    """
    outcome = run_many([(study, config, out_dir)], executor, progress=progress, keep_records=keep_records)[0]
    if isinstance(outcome, BaseException):
        raise outcome
    return outcome


def solve_here(study: str, config) -> list[tuple]:
    """Each case of ``study``'s plan solved in this process, in plan order, nothing written:
    ``(case, result)`` pairs, the result as a record would hold it (JSON data), the case as
    the plan made it (the caller plans nothing again). A case that raises raises."""
    live = _start(study, config, None)
    Batch([live], Executor(jobs=1), progress=False).outcomes()
    return [(case, live.records[case.name]["result"]) for case in live.cases]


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
    failed: set = field(default_factory=set)


def _start(study: str, config, out_dir, keep_records: bool = True) -> _Run:
    module = importlib.import_module(study)
    if out_dir is None and not keep_records:
        raise ValueError(f"{study}: keep_records=False needs an out_dir to read the records back from")
    if out_dir is not None:
        out_dir = Path(out_dir)
        (out_dir / RECORDS_DIR).mkdir(parents=True, exist_ok=True)
        remove_partial_files(out_dir / RECORDS_DIR)
    cases = module.plan(config)
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"{study}.plan: case names repeat")
    settings, code = module.settings_key(config), code_version(study)
    t0 = time.perf_counter()
    records, todo = {}, []
    stale = getattr(module, "stale_outputs", None)  # a study whose cases write files checks them too
    for case in cases:
        previous = None if out_dir is None else load_record(record_path(out_dir, case))
        if is_finished(previous, case, settings, code) and (stale is None or stale(previous, out_dir) is None):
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
    collects the results (the executor's); :meth:`outcome` waits for one study's cases,
    :meth:`outcomes` for them all."""

    def __init__(self, runs: list, executor: Executor, progress: bool):
        self.runs = runs
        self._live = [r for r in runs if isinstance(r, _Run)]
        self._reused = [tuple(r.records) if isinstance(r, _Run) else () for r in runs]
        self._errors: list[BaseException] = []
        self._futures: list = []
        self._client = self._pool = None
        self._closed = False
        self._lock = threading.Lock()
        live = self._live
        self._run_pending = [0] * len(live)  # per live study: its tasks not yet collected
        self._run_collected = [threading.Event() for _ in live]  # and then: its results written
        from tqdm import tqdm  # here: importing the engine stays light (tests/project/test_startup.py)

        self._bar = tqdm(total=sum(len(r.cases) for r in live), initial=sum(len(r.records) for r in live),
                         desc=live[0].study.rsplit(".", 1)[-1] if len(live) == 1 else "studies", unit="case",
                         disable=True if not progress or not live else None, file=sys.stderr,
                         dynamic_ncols=True)
        n_todo = sum(len(r.todo) for r in live)
        try:
            if executor.kind == "serial" or n_todo <= 1 and executor.kind != "dask":
                for run in live:  # here and now
                    for case in run.todo:
                        self._finish(run, case, execute_case(run.study, case, run.config,
                                                             reraise=run.out_dir is None))
            elif n_todo:
                self._client, self._pool, workers = open_pool(executor, n_todo)
                tasks = _tasks(live, workers)
                for k, _ in tasks:
                    self._run_pending[k] += 1
                for k, cases in tasks:
                    future = self._pool.submit(execute_cases, live[k].study, cases, live[k].config)
                    self._futures.append(future)
                    future.add_done_callback(lambda f, k=k, cases=cases: self._collect(k, cases, f))
        except BaseException:
            self.cancel()
            raise
        finally:
            for k, event in enumerate(self._run_collected):
                if self._run_pending[k] == 0 or not self._futures:
                    event.set()

    def _finish(self, run: _Run, case, partial) -> None:
        record = write_record(run.out_dir, case, complete_record(partial, run.study, run.config, run.settings, run.code))
        run.records[case.name] = record if run.keep else None
        if record.get("status") != "ok":
            run.failed.add(case.name)
        run.done = time.perf_counter()
        self._bar.update(1)

    def _collect(self, k: int, cases, future) -> None:
        # called once per task of the live study k, done or cancelled (a future runs its
        # callbacks after it wakes its waiters, so outcome() and outcomes() wait for this,
        # not for the futures)
        try:
            if not future.cancelled():
                for case, partial in zip(cases, future.result()):
                    self._finish(self._live[k], case, partial)
        except BaseException as exc:  # raised by outcome() and outcomes(), in the caller's thread
            self._errors.append(exc)
        finally:
            with self._lock:
                self._run_pending[k] -= 1
                if self._run_pending[k] <= 0:
                    self._run_collected[k].set()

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

    def outcome(self, index: int):
        """Wait for the cases of the ``index``-th study only (the others may still run): its
        :class:`Outcome`, or the exception that stopped it from starting. Raises what a
        worker raised."""
        run = self.runs[index]
        if isinstance(run, _Run):
            self._wait([self._run_collected[self._live.index(run)]])
        if self._errors:
            raise self._errors[0]
        return self._outcome(index)

    def outcomes(self) -> list:
        """Wait for every case; each study's :class:`Outcome` (or the exception that stopped
        it from starting), in the order given. Raises what a worker raised."""
        self._wait(self._run_collected)
        self.cancel(wait=True)
        if self._errors:
            raise self._errors[0]
        return [self._outcome(i) for i in range(len(self.runs))]

    def _wait(self, events) -> None:
        """Until each of ``events`` is set (in steps of a second, so that Ctrl-C is heard);
        an interruption cancels what has not started."""
        try:
            for event in events:
                while not event.wait(timeout=1.0):
                    pass
        except BaseException:
            self.cancel(wait=True)
            raise

    def _outcome(self, index: int):
        run, reused = self.runs[index], self._reused[index]
        if not isinstance(run, _Run):
            return run
        end = run.done if run.todo else time.perf_counter()
        return Outcome(records=[run.records[c.name] for c in run.cases if c.name in run.records and run.keep],
                       ran=len(run.todo), reused=len(reused), wall_time_s=max(0.0, end - run.t0),
                       reused_names=reused, failed=tuple(c.name for c in run.cases if c.name in run.failed))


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
