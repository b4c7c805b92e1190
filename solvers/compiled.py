"""The NLP's small per-angle Functions compiled to C once, cached by a hash of their code.

``casadi.CodeGenerator`` writes the C of every piece (rows, Jacobian, Hessian; the same
mapped over the structure's grid, the exchange's slots and its start sample, so the loop
over angles runs in C; and the first-order derivatives CasADi asks of the rows when it sets
up ``nlpsol``), the system's C compiler makes a shared library of it, and
``casadi.external`` loads it. A library therefore belongs to one structure and grid size. The library's
name is the sha256 of the generated code, the CasADi version and the compiler command, so
a cached library is always the code it claims to be; writing goes to a temporary name and
is renamed into place, so processes compiling at once never load a half-written file; a
process that finds another compiling the same library (its lock file, beside it) waits for
that compile and uses its file instead of compiling again (the job's pool workers build the
same structures at the same moment).

The C is two files compiled apart and linked into one library: the pieces the solvers
evaluate at ``-O1`` (as fast per evaluation as ``-O2``, bit for bit the same results, in
about 60 % of the compile time: BENCHMARKS.md, "The main job: its first run") and the
derivatives only ``nlpsol``'s set-up asks for at ``-O0`` (two fifths of the code). A caller
that knows which structures it will solve later starts their compiles in the background
(:func:`compile_ahead`; ``ankle-design reproduce`` at its start).

Where the libraries live: ``$ANKLE_DESIGN_CACHE`` if set, else ``$XDG_CACHE_HOME`` or
``~/.cache``, then ``ankle-rehab-design/casadi-<version>`` (:mod:`solvers.cache`). They
are compiled copies of what the package generates: deleting them at any time is safe (the
next solve compiles again). ``ANKLE_DESIGN_COMPILE=0`` turns compilation off; without a C
compiler, or when compiling fails, the interpreted Functions are used and the result says
so (``extra["evaluation"]``).
"""
from __future__ import annotations

import hashlib
import os
import queue
import shutil
import subprocess
import tempfile
import threading
from concurrent.futures import Future
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .cache import cache_root

try:
    import fcntl
except ImportError:  # no POSIX file locks (Windows): processes compiling at once each compile
    fcntl = None

#: the pieces the solvers evaluate, and the derivatives only nlpsol's set-up asks for
PIECE_FLAGS = ("-O1", "-fPIC")
DERIVATIVE_FLAGS = ("-O0", "-fPIC")
COMPILE_TIMEOUT_S = 300
# the pieces CasADi differentiates itself while setting up nlpsol (it never evaluates
# those derivatives during a solve, but they must exist for an external Function)
_DIFFERENTIATED = ("angle", "design", "objective", "hand")


@dataclass(frozen=True)
class Evaluation:
    """How the NLP's pieces are evaluated: ``compiled`` (with the library's path) or
    ``interpreted`` (with the reason)."""

    mode: str
    library: str | None = None
    reason: str | None = None

    def as_extra(self) -> dict:
        out = {"evaluation": self.mode}
        if self.library:
            out["compiled_library"] = self.library
        if self.reason:
            out["interpreted_because"] = self.reason
        return out


def cache_dir() -> Path:
    """Where compiled libraries are kept (safe to delete)."""
    if os.environ.get("ANKLE_DESIGN_CACHE"):
        return cache_root()
    return cache_root() / f"casadi-{ca.__version__}"


def compiler() -> str | None:
    """The C compiler to use: ``$CC`` if set (and found), else ``cc``/``gcc``/``clang``."""
    wanted = os.environ.get("CC")
    candidates = [wanted] if wanted else ["cc", "gcc", "clang"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    return None


def compilation_enabled() -> bool:
    return os.environ.get("ANKLE_DESIGN_COMPILE", "1").strip().lower() not in ("0", "no", "false", "off")


def generated_code(functions: dict) -> tuple[str, str]:
    """The C of ``functions``, and the C of the derivatives nlpsol's set-up asks for of them
    (empty when it asks for none): two files, each whole on its own."""
    pieces = ca.CodeGenerator("ankle_design_pieces", {"with_header": False})
    derivatives = ca.CodeGenerator("ankle_design_derivatives", {"with_header": False})
    differentiated = False
    for name, fn in functions.items():
        pieces.add(fn)
        if name in _DIFFERENTIATED or name.startswith(("angle_over_", "hand_over_")):
            derivatives.add(fn.forward(1))
            derivatives.add(fn.reverse(1))
            differentiated = True
    return pieces.dump(), (derivatives.dump() if differentiated else "")


def library_path(code: tuple[str, str], cc: str) -> Path:
    """Where the library of ``code`` made by ``cc`` is kept: named by the sha256 of the code,
    the CasADi version, the compiler and its flags."""
    key = hashlib.sha256("\n".join([ca.__version__, cc, *PIECE_FLAGS, *DERIVATIVE_FLAGS, *code]).encode())
    return cache_dir() / f"pieces-{key.hexdigest()[:24]}.so"


# libraries loaded in this process, by path: a process loads each at most once
_loaded: dict[str, dict] = {}
# compiles this process started in the background (compile_ahead), by library path
_ahead: dict[str, Future] = {}


def compile_pieces(functions: dict) -> tuple[dict, Evaluation]:
    """(functions, how they are evaluated): the compiled ``external`` Functions when a C
    compiler is there (compiling on a cache miss, or waiting for a compile of the same
    library already under way), else the interpreted ones unchanged."""
    if not compilation_enabled():
        return functions, Evaluation("interpreted", reason="ANKLE_DESIGN_COMPILE=0")
    cc = compiler()
    if cc is None:
        return functions, Evaluation("interpreted", reason="no C compiler found (cc, gcc, clang or $CC)")
    code = generated_code(functions)
    library = library_path(code, cc)
    try:
        _ensure_compiled(code, cc, library)  # also when loaded: a deleted cache is made again
        if str(library) not in _loaded:
            _loaded[str(library)] = {name: ca.external(name, str(library)) for name in functions}
    except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
        reason = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        return functions, Evaluation("interpreted", reason=f"compiling failed: {reason}")
    return _loaded[str(library)], Evaluation("compiled", library=str(library))


def compile_ahead(functions: dict) -> Future | None:
    """Queue the library of ``functions`` for compiling in the background, unless it is cached,
    loaded or queued already: one thread compiles the queue in order, so at most one library
    (its two compiler processes) at a time; :func:`compile_pieces` of the same functions later
    waits for it. Its future's result is the library's path (or the compile's error); None when
    there is nothing to queue."""
    global _queue
    cc = compiler() if compilation_enabled() else None
    if cc is None:
        return None
    code = generated_code(functions)
    library = library_path(code, cc)
    if str(library) in _ahead or str(library) in _loaded or library.is_file():
        return _ahead.get(str(library))
    future: Future = Future()
    _ahead[str(library)] = future
    if _queue is None:
        _queue = queue.Queue()
        threading.Thread(target=_compile_queued, name="compile ahead", daemon=True).start()
    _queue.put((code, cc, library, future))
    return future


_queue: queue.Queue | None = None


def _compile_queued() -> None:
    while True:
        code, cc, library, future = _queue.get()
        if not future.set_running_or_notify_cancel():
            continue  # compile_pieces wanted it before its turn and compiled it itself
        try:
            with _compile_lock(library):
                if not library.is_file():
                    _compile(code, cc, library)
            future.set_result(str(library))
        except BaseException as exc:  # compile_pieces meets it again and falls back
            future.set_exception(exc)


def _ensure_compiled(code: tuple[str, str], cc: str, library: Path) -> None:
    """The library on disk: cached, compiled ahead by this process (waiting for it when it is
    under way; one still queued is taken off the queue), compiled by another process meanwhile
    (waiting on its lock), or else compiled here."""
    ahead = _ahead.get(str(library))
    if ahead is not None and not ahead.cancel():  # under way or done: wait for it, not for the queue
        ahead.result()  # its error, if any, is this compile's
    if library.is_file():
        return
    with _compile_lock(library):
        if not library.is_file():  # another process may have made it while this one waited
            _compile(code, cc, library)


@contextmanager
def _compile_lock(library: Path):
    """Held while ``library`` is compiled: one process compiles, any other waits for it and
    then uses its file. The lock file is empty; deleting it with the rest of the cache at any
    time is safe (a process that then finds none compiles again: same name, atomic rename)."""
    library.parent.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    with open(library.with_suffix(".lock"), "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def prepared_pieces(config, compile: bool = True) -> tuple:
    """(built, functions, evaluation) for ``config``'s structure: the small pieces of
    :func:`solvers.grid_nlp.pieces`, and the Functions the solvers evaluate (compiled when
    ``compile`` and a C compiler allow it, else the interpreted ones, with the reason).
    Compiled, they include the per-angle pieces mapped over the structure's angle counts
    (:func:`solvers.grid_nlp.mapped_pieces`), so one library serves the full grid, the
    exchange's slots and its start sample."""
    from .grid_nlp import pieces  # oracle imports nothing from here

    built = pieces(config)
    if not compile:
        return built, built["functions"], Evaluation("interpreted", reason="compile=False")
    functions, evaluation = compile_pieces(_with_maps(built, config))
    return built, functions, evaluation


def compile_structure_ahead(config, multi_setting: bool = False) -> list[Future]:
    """Start the compiles a solver of ``config``'s structure will ask for
    (:func:`compile_ahead`): its pieces (:func:`prepared_pieces`), and with ``multi_setting``
    the hand-torque pieces a :class:`~solvers.multi_setting.MultiSettingSolver` adds."""
    return [f for f in map(compile_ahead, structure_functions(config, multi_setting)) if f is not None]


def structure_functions(config, multi_setting: bool = False) -> list[dict]:
    """The sets of Functions a solver of ``config``'s structure compiles, one library each: its
    pieces and their maps, and with ``multi_setting`` the hand-torque pieces."""
    from .grid_nlp import pieces
    from .multi_setting_pieces import hand_pieces  # neither imports anything from here

    return [_with_maps(pieces(config), config), *([hand_pieces(config, config.points)] if multi_setting else [])]


def _with_maps(built: dict, config) -> dict:
    """The pieces and their maps over the structure's angle counts: what one library holds."""
    from .grid_nlp import angle_counts, mapped_pieces

    return {**built["functions"], **mapped_pieces(built["functions"], angle_counts(config))}


def _compile(code: tuple[str, str], cc: str, library: Path) -> None:
    """The pieces and their derivatives compiled apart (two compiler processes at once) and
    linked into ``library``, written under a temporary name and renamed into place."""
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as tmp:
        objects, running = [], []
        for stem, text, flags in (("pieces", code[0], PIECE_FLAGS), ("derivatives", code[1], DERIVATIVE_FLAGS)):
            if text:
                source, obj = Path(tmp) / f"{stem}.c", Path(tmp) / f"{stem}.o"
                source.write_text(text)
                objects.append(str(obj))
                running.append(_start([cc, *flags, "-c", str(source), "-o", str(obj)]))
        try:
            for proc in running:
                _finish(cc, proc)
        finally:  # one failed: the other is not left running into the removed folder
            for proc in running:
                if proc.poll() is None:
                    proc.kill()
                    proc.communicate()
        out = Path(tmp) / library.name
        _finish(cc, _start([cc, "-shared", *objects, "-o", str(out), "-lm"]))
        os.replace(out, library)  # atomic: another process sees the whole file or none


def _start(command: list[str]) -> subprocess.Popen:
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(cc: str, proc: subprocess.Popen) -> None:
    """Wait for one compiler process; its failure (exit code and the end of its messages) raised."""
    try:
        _, stderr = proc.communicate(timeout=COMPILE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise
    if proc.returncode != 0:
        raise RuntimeError(f"{cc} exited {proc.returncode}: {stderr.strip()[-300:]}")
