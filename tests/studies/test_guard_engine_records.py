"""The engine's records, keys, code version, resume and writes, judged on a study of closed
forms, so that each check is fast and its expected value is known without the engine.

This module is itself the study the engine runs (``plan``, ``settings_key`` and
``solve_case`` below): each case is a number, its result the number times the config's
``scale``, so every record's result is checked against that product. The spawned workers of
the pool test import this module by its name, as they import a real study. The code
version is checked on a small tree of packages written here, against a sha256 computed by
hand over the files that tree's study imports.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import platform
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from noop_study import NoopConfig
from solvers.atomic import PARTIAL_MARK, atomic_path, write_text
from studies import engine
from studies.engine import provenance
from solvers.json_data import jsonable

STUDY = __name__  # the engine imports this module as the study


@dataclasses.dataclass(frozen=True)
class TinyConfig:
    """``values``: one case each (they only pick cases, not in the key); ``fail``: the indices
    whose case raises; ``jobs``, ``scheduler``: where the cases run."""

    values: tuple = (1.0, 2.0, 3.0)
    scale: float = 2.0
    fail: tuple = ()
    jobs: int = 1
    scheduler: str | None = None


@dataclasses.dataclass(frozen=True)
class Cell:
    index: int
    value: float

    @property
    def name(self) -> str:
        return f"cell-{self.index}"


def plan(config: TinyConfig) -> list[Cell]:
    return [Cell(i, v) for i, v in enumerate(config.values)]


def settings_key(config: TinyConfig) -> str:
    return provenance.config_digest(config, leave_out=("values",))


def solve_case(case: Cell, config: TinyConfig, cache: dict) -> dict:
    if case.index in config.fail:
        raise RuntimeError(f"planted failure in {case.name}")
    cache["cases"] = cache.get("cases", 0) + 1
    return {"product": np.float64(case.value * config.scale), "index": np.int64(case.index),
            "positive": np.bool_(case.value > 0), "solve_time_s": 1e-3}


RECORD_FIELDS = {"study", "case", "name", "status", "error", "traceback", "result", "wall_time_s", "worker",
                 "settings_key", "code_version", "config", "versions"}


def _comparable(outcome) -> list:
    return [engine.comparable(r) for r in outcome.records]


# --- a record: what it holds, on disk and in memory -----------------------------------------------

def test_each_case_is_one_record_holding_its_closed_form_result_and_its_provenance(tmp_path):
    config = TinyConfig()
    solved = engine.process_cache(STUDY).get("cases", 0)
    t0 = time.perf_counter()
    outcome = engine.run(STUDY, config, tmp_path)
    elapsed = time.perf_counter() - t0
    assert (outcome.ran, outcome.reused, outcome.failed, outcome.reused_names) == (3, 0, (), ())
    # the study's cache is this process's, one dict for every case it solves here
    assert engine.process_cache(STUDY)["cases"] == solved + 3
    assert isinstance(outcome.wall_time_s, float) and 0.0 <= outcome.wall_time_s <= elapsed
    assert sorted(p.name for p in (tmp_path / engine.RECORDS_DIR).iterdir()) == ["cell-0.json", "cell-1.json",
                                                                                  "cell-2.json"]
    for k, (value, record) in enumerate(zip(config.values, outcome.records)):
        assert set(record) == RECORD_FIELDS
        assert record["name"] == f"cell-{k}" and record["case"] == {"index": k, "value": value}
        assert record["study"] == STUDY and record["status"] == "ok"
        assert record["error"] is None and record["traceback"] is None
        assert record["result"] == {"product": 2.0 * value, "index": k, "positive": True, "solve_time_s": 1e-3}
        assert record["result"]["positive"] is True and type(record["result"]["index"]) is int
        assert record["config"] == {"values": [1.0, 2.0, 3.0], "scale": 2.0, "fail": [], "jobs": 1, "scheduler": None}
        assert record["settings_key"] == settings_key(config) and record["code_version"] == engine.code_version(STUDY)
        assert record["versions"]["python"] == platform.python_version()
        assert record["versions"]["numpy"] == np.__version__
        assert record["worker"] == os.getpid()  # the serial executor: this process
        assert 0.0 <= record["wall_time_s"] <= elapsed
        text = (tmp_path / engine.RECORDS_DIR / f"{record['name']}.json").read_text(encoding="utf-8")
        assert json.loads(text) == record  # what a rerun reads back is what the run returned
        # one field a line (a record is read, and two runs' records diffed, by people)
        assert text.startswith('{\n "study": ') and '\n "status": "ok",\n' in text and text.endswith("\n}\n")


def test_a_rerun_reuses_each_finished_record_and_runs_again_each_that_is_not(tmp_path):
    """Finished: ``ok``, this case's name and every field of its case, these settings, this
    code. Each spoiled one way (one record each), next to one left whole."""
    config = TinyConfig(values=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0))
    first = engine.run(STUDY, config, tmp_path)
    records = tmp_path / engine.RECORDS_DIR
    before = {p.name: p.read_bytes() for p in records.iterdir()}
    again = engine.run(STUDY, config, tmp_path)
    assert (again.ran, again.reused) == (0, 8) and again.reused_names == tuple(f"cell-{k}" for k in range(8))
    assert again.records == first.records and {p.name: p.read_bytes() for p in records.iterdir()} == before

    def spoil(k, **change):
        path = records / f"cell-{k}.json"
        path.write_text(json.dumps({**json.loads(path.read_text()), **change}), encoding="utf-8")

    (records / "cell-0.json").write_text(before["cell-0.json"].decode()[:60])  # cut off
    spoil(1, status="error")
    spoil(2, case={"index": 2, "value": 30.0})  # the same name, another case
    spoil(3, code_version="0" * 16)
    spoil(4, settings_key="0" * 16)
    spoil(5, name="cell-50")
    (records / "cell-6.json").write_text("[1, 2]")  # JSON, not a record
    left = records / f".cell-7.json{PARTIAL_MARK}abcd1234.json"  # a killed run's unfinished write
    left.write_text('{"stu')
    third = engine.run(STUDY, config, tmp_path)
    assert (third.ran, third.reused) == (7, 1) and third.reused_names == ("cell-7",)
    assert _comparable(third) == _comparable(first)
    assert not left.exists() and sorted(p.name for p in records.iterdir()) == sorted(before)
    # other settings: nothing reused; other values picked: only the common cases reused
    assert engine.run(STUDY, dataclasses.replace(config, scale=3.0), tmp_path / "s").reused == 0
    assert engine.run(STUDY, dataclasses.replace(config, values=(1.0, 2.0, 9.0)), tmp_path).reused_names == (
        "cell-0", "cell-1")


def test_a_case_that_raises_is_an_error_record_and_one_line_on_stderr(tmp_path, capsys):
    config = TinyConfig(values=(1.0, 2.0, 3.0), fail=(1,))
    outcome = engine.run(STUDY, config, tmp_path)
    assert outcome.failed == ("cell-1",) and engine.errors(outcome.records) == ["cell-1"]
    bad = outcome.records[1]
    assert set(bad) == RECORD_FIELDS and bad["status"] == "error" and bad["result"] is None
    assert bad["error"] == "RuntimeError: planted failure in cell-1"
    assert bad["traceback"].startswith("Traceback (most recent call last)") and "in solve_case" in bad["traceback"]
    assert [r["result"]["product"] for r in outcome.records if r["status"] == "ok"] == [2.0, 6.0]
    assert engine.run(STUDY, config, tmp_path).ran == 1  # an error record is never reused
    capsys.readouterr()
    assert engine.report_errors("tiny", [], tmp_path) == 0 and capsys.readouterr() == ("", "")
    assert engine.report_errors("tiny", engine.errors(outcome.records), tmp_path) == 1
    assert capsys.readouterr() == ("", f"ankle-design tiny: error: 1 case raised (cell-1); tracebacks in "
                                       f"{tmp_path / engine.RECORDS_DIR}/\n")


def test_without_an_out_dir_nothing_is_written_and_a_case_that_raises_raises(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = TinyConfig()
    written = engine.run(STUDY, config, tmp_path / "out")
    here = engine.run(STUDY, config)
    assert _comparable(here) == _comparable(written) and list(tmp_path.iterdir()) == [tmp_path / "out"]
    pairs = engine.solve_here(STUDY, config)
    assert [case for case, _ in pairs] == plan(config)
    assert [result["product"] for _, result in pairs] == [2.0, 4.0, 6.0]
    failing = dataclasses.replace(config, fail=(2,))
    with pytest.raises(RuntimeError, match="planted failure in cell-2"):
        engine.solve_here(STUDY, failing)
    with pytest.raises(RuntimeError, match="planted failure in cell-2"):
        engine.run(STUDY, failing)
    with pytest.raises(ValueError, match="keep_records=False needs an out_dir"):
        engine.run(STUDY, config, keep_records=False)
    assert list(tmp_path.iterdir()) == [tmp_path / "out"]


def test_records_are_kept_unless_asked_and_read_back_in_plan_order(tmp_path):
    config = TinyConfig()
    kept = engine.submit_many([(STUDY, config, tmp_path / "a")]).outcomes()[0]
    assert [r["result"]["product"] for r in kept.records] == [2.0, 4.0, 6.0]
    many = engine.run_many([(STUDY, config, tmp_path / "b")])[0]
    assert _comparable(many) == _comparable(kept)
    left = engine.run(STUDY, config, tmp_path / "c", keep_records=False)
    assert left.records == [] and left.ran == 3
    read = list(engine.iter_records(tmp_path / "c", plan(config)))
    assert [engine.comparable(r) for r in read] == _comparable(kept)


def test_two_processes_give_the_records_this_process_gives(tmp_path):
    """A pool of two spawned processes (they import this module) for this study and the no-op
    study at once: each study's records in plan order, equal to a serial run's, made in the
    workers; and the batch's outcomes come (a lost result would leave them waiting)."""
    config = TinyConfig(values=(1.0, 2.0, 3.0, 4.0))
    serial = engine.run(STUDY, config, tmp_path / "serial")
    noop_serial = engine.run("noop_study", NoopConfig(3), tmp_path / "noop-serial")
    batch = engine.submit_many([(STUDY, config, tmp_path / "pool"), ("noop_study", NoopConfig(3), tmp_path / "noop")],
                               engine.Executor(jobs=2))
    box: dict = {}

    def wait():
        try:
            box["outcomes"] = batch.outcomes()
        except BaseException as exc:  # re-raised below, in the test's thread
            box["error"] = exc

    waiter = threading.Thread(target=wait, daemon=True)
    waiter.start()
    waiter.join(timeout=60.0)
    if waiter.is_alive():
        batch.cancel()
        pytest.fail("the pool's outcomes did not come within 60 s (a task's results never collected)")
    if "error" in box:
        raise box["error"]
    pooled, noop = box["outcomes"]
    assert _comparable(pooled) == _comparable(serial) and _comparable(noop) == _comparable(noop_serial)
    assert pooled.ran == 4 and noop.ran == 3
    assert os.getpid() not in {r["worker"] for r in pooled.records + noop.records}
    on_disk = [json.loads((tmp_path / "pool" / engine.RECORDS_DIR / f"cell-{k}.json").read_text()) for k in range(4)]
    assert on_disk == pooled.records


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_names_the_study_and_counts_its_cases(tmp_path, monkeypatch):
    """On a terminal, ``progress=True``: a bar named by the study's last name part (a
    dotted study name, as every real study's), nothing when ``progress`` is off."""
    monkeypatch.setitem(sys.modules, "studies.tiny_closed_form", sys.modules[STUDY])
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    engine.run("studies.tiny_closed_form", TinyConfig(), tmp_path / "quiet")
    assert terminal.getvalue() == ""
    engine.run("studies.tiny_closed_form", TinyConfig(), tmp_path / "bar", progress=True)
    text = terminal.getvalue()
    assert "tiny_closed_form: 100%" in text and "3/3" in text and "studies:" not in text


# --- plain JSON data ------------------------------------------------------------------------------

def test_study_values_become_plain_json_data():
    value = {"f": np.float64(1.5), "i": np.int64(-3), "b": np.bool_(True), "t": True, "arr": np.array([[1.0, 2.5]]),
             "pair": (1, 2.0), "nan": float("nan"), "inf": np.float64(-np.inf), "path": Path("out") / "a.json",
             "nested": {"_kept": 1, "deep": [{"_x": 2, "y": 3}]}, 7: "a number key"}
    out = jsonable(value)
    assert out == {"f": 1.5, "i": -3, "b": True, "t": True, "arr": [[1.0, 2.5]], "pair": [1, 2.0], "nan": None,
                   "inf": None, "path": str(Path("out") / "a.json"), "nested": {"_kept": 1, "deep": [{"_x": 2, "y": 3}]},
                   "7": "a number key"}
    assert type(out["f"]) is float and type(out["i"]) is int and out["b"] is True and out["t"] is True
    assert type(out["arr"][0][1]) is float and json.loads(json.dumps(out, allow_nan=False)) == out
    assert jsonable(value, private=False)["nested"] == {"deep": [{"y": 3}]}  # at any depth


# --- keys and digests -----------------------------------------------------------------------------

def test_a_settings_key_is_the_sha256_of_the_sorted_json_settings():
    by_hand = hashlib.sha256(b'{"a": 0.5, "b": [1, 2]}').hexdigest()[:16]
    assert provenance.settings_digest({"b": [1, 2], "a": 0.5}) == by_hand
    assert provenance.settings_digest({"a": np.float64(0.5), "b": (np.int64(1), 2)}) == by_hand
    assert provenance.settings_digest({"a": 0.5, "b": [1, 3]}) != by_hand
    # a config's: without the fields that pick cases or say where they run
    base = hashlib.sha256(b'{"fail": [], "scale": 2.0}').hexdigest()[:16]
    assert settings_key(TinyConfig()) == base
    assert settings_key(TinyConfig(values=(9.0,), jobs=2, scheduler="tcp://host:8786")) == base
    assert settings_key(TinyConfig(scale=2.5)) != base and settings_key(TinyConfig(fail=(0,))) != base


def test_a_file_digest_is_the_sha256_of_all_its_bytes(tmp_path):
    data = np.random.default_rng(7).bytes(5 * (1 << 19) + 3)  # 2.5 MiB and 3 bytes: several reads
    path = tmp_path / "f.bin"
    path.write_bytes(data)
    assert provenance.file_digest(path) == hashlib.sha256(data).hexdigest()
    (tmp_path / "empty").write_bytes(b"")
    assert provenance.file_digest(tmp_path / "empty") == hashlib.sha256(b"").hexdigest()


#: a study's tree: every import form the closure follows, a data file named by its path, a
#: module named in a ``"module:function"`` string, and files the study does not import
TREE = {
    "formulation/__init__.py": "",
    "formulation/model.py": "def load():\n    return 1.0\n",
    "formulation/unused.py": "x = 1\n",
    "solvers/__init__.py": "",
    "solvers/fit.py": "def run():\n    return 2.0\n",
    "studies/__init__.py": "",
    "studies/shared.py": "import numpy\n",
    "studies/data/table.csv": "a,b\n1,2\n",
    "studies/data/unused.csv": "c\n3\n",
    "studies/mini/__init__.py": "from .cells import solve\n",
    "studies/mini/cells.py": ("from formulation.model import load\nfrom .. import shared\n"
                              "TABLE = 'data/table.csv'\nSECTION = 'solvers.fit:run'\n"
                              "HELP = 'mini/unused.py'  # a file named in a text, not imported\n"
                              "def solve():\n    return load()\n"),
    "studies/mini/unused.py": "y = 2\n",
    "ankle_design/__init__.py": "",
}
CLOSURE = ["formulation/__init__.py", "formulation/model.py", "solvers/__init__.py", "solvers/fit.py",
           "studies/__init__.py", "studies/data/table.csv", "studies/mini/__init__.py", "studies/mini/cells.py",
           "studies/shared.py"]


def _by_hand(root: Path) -> str:
    h = hashlib.sha256()
    for rel in CLOSURE:
        h.update(rel.encode() + b"\0" + (root / rel).read_bytes() + b"\0")
    return h.hexdigest()[:16]


def test_the_code_version_is_the_digest_of_the_files_the_study_imports_and_names(tmp_path):
    for rel, text in TREE.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text, encoding="utf-8")
    closure = provenance.closure_files("studies.mini", tmp_path)
    assert [p.relative_to(tmp_path).as_posix() for p in closure] == CLOSURE
    before = provenance.code_version("studies.mini", tmp_path)
    assert before == _by_hand(tmp_path)
    for rel in ("formulation/unused.py", "studies/mini/unused.py", "studies/data/unused.csv"):
        (tmp_path / rel).write_text("edited = True\n", encoding="utf-8")
    assert provenance.code_version("studies.mini", tmp_path) == before  # nothing the study runs
    (tmp_path / "studies/data/table.csv").write_text("a,b\n1,3\n", encoding="utf-8")
    after = provenance.code_version("studies.mini", tmp_path)
    assert after != before and after == _by_hand(tmp_path)


# --- writes ---------------------------------------------------------------------------------------

def test_an_interrupted_write_leaves_the_old_file_whole_and_no_partial_file(tmp_path):
    path = write_text(tmp_path / "sub" / "r.json", "old\n")
    with pytest.raises(RuntimeError, match="interrupted"):
        with atomic_path(path) as tmp:
            tmp.write_text("half", encoding="utf-8")
            raise RuntimeError("interrupted")
    assert path.read_text() == "old\n" and sorted(p.name for p in path.parent.iterdir()) == ["r.json"]
    plain = tmp_path / "sub" / "plain.txt"
    plain.write_text("x")
    assert write_text(path, "new\n") == path and path.read_text() == "new\n"
    assert path.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777  # the mode a plain open() gives
