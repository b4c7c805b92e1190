"""The compile cache's sharing (solvers/compiled.py): two processes compiling one library at
once compile it once, a compile started ahead is waited for and not repeated, one still
queued is taken off the queue by the solver that needs it first; and (slow) the patients and
tradeoff sections of ``ankle-design reproduce`` on an empty cache compile nothing on the main
thread, so the structures listed ahead miss none (the other direction, each listed structure
one the quick run loaded, is in ``tests/studies/test_reproduce.py``).

Each compile is seen through a C compiler wrapper (``$CC``) that logs its arguments and then
runs the system's compiler, slowly for a source that names ``slow_piece``."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import casadi as ca
import pytest

from solvers import compiled

REAL_CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def logging_compiler(tmp_path: Path, pause_s: float = 0.0) -> tuple[Path, Path]:
    """(wrapper, log): a compiler that appends one line per object compile (``-c``) to the log
    and sleeps ``pause_s`` first, or 4 s for a source naming ``slow_piece``."""
    log, wrapper = tmp_path / "cc.log", tmp_path / "cc-wrapper"
    wrapper.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        for a in "$@"; do
          case "$a" in
            *.c) echo "$a" >> {log}; if grep -q slow_piece "$a"; then sleep 4; else sleep {pause_s}; fi;;
          esac
        done
        exec {REAL_CC} "$@"
        """))
    wrapper.chmod(0o755)
    return wrapper, log


def compiles(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def doubling(name: str) -> dict:
    x = ca.SX.sym("x")
    return {name: ca.Function(name, [x], [2 * x])}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ANKLE_DESIGN_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("ANKLE_DESIGN_COMPILE", raising=False)
    return tmp_path / "cache"


def test_two_processes_compiling_one_library_at_once_compile_it_once(tmp_path, cache):
    wrapper, log = logging_compiler(tmp_path, pause_s=1.5)
    # each process waits for the other to be ready, so both ask for the library inside the
    # first one's compile (1.5 s): without the lock both would compile it
    program = textwrap.dedent("""\
        import pathlib, sys, time
        import casadi as ca
        from solvers.compiled import compile_pieces
        me, other = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
        me.touch()
        while not other.exists():
            time.sleep(0.01)
        x = ca.SX.sym("x")
        fns, ev = compile_pieces({"shared_piece": ca.Function("shared_piece", [x], [2 * x])})
        print(ev.mode, float(fns["shared_piece"](3.0)))
        """)
    env = {**os.environ, "CC": str(wrapper), "ANKLE_DESIGN_CACHE": str(cache)}
    procs = [subprocess.Popen([sys.executable, "-c", program, str(tmp_path / f"ready{i}"), str(tmp_path / f"ready{1 - i}")],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in (0, 1)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-500:] for o in outs]
    assert [o[0].split() for o in outs] == [["compiled", "6.0"]] * 2
    assert compiles(log) == 1


def test_a_compile_started_ahead_is_waited_for_and_not_repeated(tmp_path, cache, monkeypatch):
    wrapper, log = logging_compiler(tmp_path, pause_s=1.0)
    monkeypatch.setenv("CC", str(wrapper))
    future = compiled.compile_ahead(doubling("ahead_piece"))
    assert future is not None
    while not future.running():  # under way on the background thread (its compile takes 1 s)
        assert not future.done()
        time.sleep(0.01)
    fns, evaluation = compiled.compile_pieces(doubling("ahead_piece"))
    assert future.done() and evaluation.mode == "compiled" and evaluation.library == future.result()
    assert float(fns["ahead_piece"](4.0)) == 8.0
    assert compiles(log) == 1
    assert compiled.compile_ahead(doubling("ahead_piece")) in (None, future)  # cached: nothing queued again


def test_a_queued_compile_is_taken_by_the_solver_that_needs_it_first(tmp_path, cache, monkeypatch):
    """The queue compiles one library at a time; a solver wanting the second while the first
    is compiling compiles it itself at once, and the queue then skips it."""
    wrapper, log = logging_compiler(tmp_path)
    monkeypatch.setenv("CC", str(wrapper))
    slow = compiled.compile_ahead(doubling("slow_piece"))
    queued = compiled.compile_ahead(doubling("queued_piece"))
    t0 = time.perf_counter()
    _, evaluation = compiled.compile_pieces(doubling("queued_piece"))
    waited = time.perf_counter() - t0
    assert evaluation.mode == "compiled" and queued.cancelled()
    assert not slow.done() and waited < 4.0  # it did not wait behind the slow compile
    slow.result(timeout=60)
    assert compiles(log) == 2


def test_an_ahead_compile_that_fails_gives_the_interpreted_pieces_and_why(tmp_path, cache, monkeypatch):
    failing = tmp_path / "failing-cc"
    failing.write_text("#!/bin/sh\necho 'no such header' >&2\nexit 3\n")
    failing.chmod(0o755)
    monkeypatch.setenv("CC", str(failing))
    future = compiled.compile_ahead(doubling("broken_piece"))
    fns, evaluation = compiled.compile_pieces(doubling("broken_piece"))
    # failed on the background thread, or taken off the queue and failed here
    assert future.cancelled() or future.exception() is not None
    assert evaluation.mode == "interpreted" and "exited 3" in evaluation.reason and "no such header" in evaluation.reason
    assert float(fns["broken_piece"](1.5)) == 3.0


@pytest.mark.slow
def test_on_an_empty_cache_the_ahead_sections_compile_nothing_on_the_main_thread(tmp_path, cache, monkeypatch):
    """The other direction (slow: the two sections on an empty cache): everything the patients
    and tradeoff sections compile was compiled by the background thread."""
    from studies import cli

    threads = []
    original = compiled._compile
    monkeypatch.setattr(compiled, "_compile", lambda *a: (threads.append(threading.current_thread().name), original(*a)))
    code = cli.main(["reproduce", "--quick", "--only", "patients", "tradeoff", "--out", str(tmp_path / "out"),
                     "--no-progress", "--no-pdf"])
    assert code == 0
    assert threads and set(threads) == {"compile ahead"}, threads
