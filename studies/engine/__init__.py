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
* ``aggregate(records, config) -> summary``, pure over the records, and
  ``write_outputs(summary, config, out_dir)``, the files of that summary.

The engine owns the rest. :func:`run` writes one JSON record per case,
``<out>/records/<case name>.json``, atomically (:mod:`solvers.atomic`), as each case
finishes: the case, the study's config, the result, ``status`` (``ok`` or ``error``, with
the exception and its traceback when ``solve_case`` raised), the wall time, the package
versions and the code version (:mod:`studies.engine.provenance`). A rerun skips a case whose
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

A study whose cases write files of their own (the report sections of ``reproduce``) defines
``stale_outputs(record, out_dir) -> str | None``: why a finished record no longer matches
the files on disk (a listed file missing or edited), or None; the engine reuses a record
only when it says None.

A study may also define ``case_cost(case, config) -> float``, a rough estimate of a case's
seconds: the cases then go to the workers longest first, in chunks of about the same cost
(:func:`cost_chunks`), so that no long case is left to run alone at the end. It orders
the work only; a record does not depend on it. :func:`run_many` runs several studies on one
executor (one pool, their cases balanced together), as ``ankle-design reproduce`` does.

Executors (:class:`Executor`): ``serial`` (in this process), a local process pool
(``jobs`` > 1, spawned processes), or Dask distributed (``scheduler="tcp://host:8786"``,
the ``cluster`` extra), all through ``concurrent.futures``. A case's record does not depend
on which ran it, wall times aside.

This package's namespace is the engine's interface (``from studies import engine``, then
``engine.run``); its pieces: :mod:`.executor` (where cases run), :mod:`.worker` (what runs
there, the per-process cache), :mod:`.balance` (cases cut into tasks), :mod:`.records`
(a record on disk) and :mod:`.batch` (the run: its studies on one executor, the outcome).
"""

from __future__ import annotations

from .provenance import code_version
from .balance import CHUNKS_PER_WORKER, COST_CHUNKS_PER_WORKER, MAX_CHUNK, chunks, cost_chunks
from .executor import (Executor, ExecutorError, RunsOnExecutor, add_executor_arguments, check_scheduler, connect,
                       default_jobs)
from .records import (RECORDS_DIR, VOLATILE_FIELDS, comparable, errors, is_finished, iter_records, load_record,
                      record_path, report_errors, report_failures)
from .batch import Batch, Outcome, case_config, run, run_many, solve_here, submit_many
from .worker import execute_case, execute_cases, process_cache

__all__ = [
    "CHUNKS_PER_WORKER", "COST_CHUNKS_PER_WORKER", "MAX_CHUNK", "RECORDS_DIR", "VOLATILE_FIELDS", "Batch",
    "Executor", "ExecutorError", "Outcome", "add_executor_arguments", "case_config", "check_scheduler", "chunks",
    "code_version", "comparable", "connect", "cost_chunks", "default_jobs", "errors", "execute_case",
    "execute_cases", "is_finished", "iter_records", "load_record", "process_cache", "record_path",
    "report_errors", "report_failures", "run", "run_many", "submit_many",
]
