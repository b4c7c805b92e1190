"""A batch of studies on one pool: one study's outcome is there as soon as its own cases are
done, while another study of the batch still runs; and the pool's processes run at the
niceness asked for (reproduce's prefetch keeps its own core that way)."""
from __future__ import annotations

import os
import threading
import time

import pytest

from noop_study import NoopConfig
from gate_study import GateConfig
from studies import engine
from studies.engine.executor import open_pool


def test_one_study_of_a_batch_is_done_while_another_still_runs(tmp_path):
    gate = tmp_path / "open"
    batch = engine.submit_many([("gate_study", GateConfig(str(gate)), tmp_path / "gate"),
                                ("noop_study", NoopConfig(3), tmp_path / "noop")], engine.Executor(jobs=2))
    try:
        got = {}
        waiter = threading.Thread(target=lambda: got.setdefault("noop", batch.outcome(1)), daemon=True)
        waiter.start()
        waiter.join(timeout=30)
        assert "noop" in got, "the noop study's outcome waited for the gated study"
        assert not gate.exists() and got["noop"].ran == 3 and not got["noop"].failed
        assert [r["result"]["index"] for r in got["noop"].records] == [0, 1, 2]
        gate.touch()
        gated = batch.outcome(0)
        assert gated.ran == 1 and gated.records[0]["result"] == {"opened": True}
        assert [o.ran for o in batch.outcomes()] == [1, 3]
    finally:
        gate.touch()
        batch.cancel(wait=True)


def test_a_worker_error_reaches_the_study_waited_for(tmp_path):
    """A study that cannot start is its outcome (an exception), the others unaffected."""
    batch = engine.submit_many([("noop_study", NoopConfig(2), tmp_path / "a"),
                                ("no_such_study_module", NoopConfig(2), tmp_path / "b")], engine.Executor(jobs=2))
    try:
        assert batch.outcome(0).ran == 2
        assert isinstance(batch.outcome(1), BaseException)
    finally:
        batch.cancel(wait=True)


@pytest.mark.parametrize("nice", [0, 3])
def test_the_pool_runs_at_the_niceness_asked_for(nice):
    _, pool, workers = open_pool(engine.Executor(jobs=2, nice=nice), 2)
    try:
        here = os.nice(0)
        seen = {pool.submit(os.nice, 0).result(timeout=60) for _ in range(4)}
        assert workers == 2 and seen == {min(19, here + nice)}
    finally:
        pool.shutdown(wait=True)


@pytest.mark.parametrize("bad", [-1, 20, True, 1.5])
def test_a_niceness_out_of_range_is_refused_naming_it(bad):
    with pytest.raises(ValueError, match=r"Executor\.nice = .*0\.\.19"):
        engine.Executor(jobs=2, nice=bad)


def test_the_niceness_is_in_the_description():
    assert engine.Executor(jobs=2, nice=10).describe() == "2 local processes (nice +10)"
    assert engine.Executor(jobs=2).describe() == "2 local processes"
