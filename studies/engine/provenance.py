"""What a result depends on besides its inputs: the package versions and the code itself.

:func:`code_version` is a digest of the code one study runs: the source files of its
module's closure, the modules it imports, transitively, inside the project's packages
(:data:`PACKAGES`), read from the source with :mod:`ast` without running it
(:func:`closure_files`), and the data files those modules name. Editing any of those files
changes the study's version, so a record made by other code is never reused as if it were
this code's; adding or editing a file the study does not import changes nothing, so an
unrelated change reruns no case. :func:`file_digest` lets a record state exactly which bytes
it wrote.
"""
from __future__ import annotations

import ast
import functools
import dataclasses
import hashlib
import importlib.metadata
import json
import platform
import re
from pathlib import Path

#: the project's packages: a study's closure is followed inside them (their imports of
#: other packages are the versions' business, :func:`versions`)
PACKAGES = ("formulation", "solvers", "studies", "ankle_design")
DISTRIBUTIONS = ("ankle-rehab-design", "numpy", "scipy", "matplotlib", "casadi", "tabulate")
#: a string constant that names a module of the packages and a name in it, as a lazily
#: resolved ``"module:function"`` does (the report's sections, studies.paper.job)
_MODULE_TEXT = re.compile(rf"^(?:{'|'.join(PACKAGES)})(?:\.\w+)*:\w+$")


def versions() -> dict:
    """Python's and the numerical packages' versions (None for one not installed); a copy,
    read once per process (reading package metadata is slow)."""
    return dict(_versions())


@functools.cache
def _versions() -> dict:
    out = {"python": platform.python_version()}
    for dist in DISTRIBUTIONS:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out


def source_root() -> Path:
    """The directory that holds the packages (a checkout's root, or site-packages)."""
    return Path(__file__).resolve().parents[2]


def _module_file(root: Path, name: str) -> Path | None:
    base = root.joinpath(*name.split("."))
    for path in (base.parent / f"{base.name}.py", base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _data_files(root: Path) -> dict:
    """{path relative to its top package: file} of every file of the packages but their
    sources (``"data/segments.csv"`` -> formulation/data/segments.csv)."""
    out = {}
    for package in PACKAGES:
        for path in (root / package).rglob("*"):
            if path.is_file() and path.suffix not in (".py", ".pyc"):
                out.setdefault(package, {})[path.relative_to(root / package).as_posix()] = path
    return out


#: (path, mtime, size) -> what the file names: each source is parsed once per process
_NAMED: dict = {}


def _named(root: Path, name: str, path: Path, data: dict) -> tuple[set, set]:
    """(module names, data files) that the source of module ``name`` names: every import in
    it (lazy ones inside functions included, relative ones resolved), the modules of
    ``from package import module``, ``"module:function"`` string constants, and string
    constants naming a data file of its top package (``"data/segments.csv"``)."""
    stat = path.stat()
    key = (path, stat.st_mtime_ns, stat.st_size)
    if key in _NAMED:
        return _NAMED[key]
    tree = ast.parse(path.read_bytes(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    own_data = data.get(name.split(".")[0], {})
    modules, files = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            parts = package.split(".")[:len(package.split(".")) + 1 - node.level] if node.level else []
            base = ".".join(parts + ([node.module] if node.module else []))
            modules.add(base)
            modules.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if _MODULE_TEXT.match(node.value):
                modules.add(node.value.split(":")[0])
            elif node.value in own_data:
                files.add(own_data[node.value])
    _NAMED[key] = modules, files
    return modules, files


def closure_files(study: str, root: Path | None = None) -> list[Path]:
    """The files the code of module ``study`` is made of, sorted: its source, the source of
    every module of :data:`PACKAGES` it imports, transitively (with the packages' own
    ``__init__`` modules, which an import runs), and the data files they name. Read with
    :mod:`ast` from the files under ``root`` (default: :func:`source_root`), not imported."""
    root = Path(root) if root is not None else source_root()
    data = _data_files(root)
    seen, files, todo = set(), set(), [study]
    while todo:
        name = todo.pop()
        parts = name.split(".")
        if name in seen or parts[0] not in PACKAGES:
            continue
        seen.add(name)
        path = _module_file(root, name)
        if path is None:  # a name imported from a module, not a module
            continue
        files.add(path)
        modules, named_files = _named(root, name, path, data)
        files |= named_files
        todo += [".".join(parts[:k]) for k in range(1, len(parts))] + sorted(modules - seen)
    return sorted(files)


@functools.cache
def _code_version(study: str) -> str:
    return code_version(study, source_root())


def code_version(study: str, root: Path | None = None) -> str:
    """sha256 (16 hex digits) over the path (relative to ``root``) and bytes of each of
    :func:`closure_files`: the version of the code study ``study`` (a module's import name,
    ``"studies.classical"``) runs. Without ``root``, the running tree's, read once per process."""
    if root is None:
        return _code_version(study)
    root = Path(root)
    h = hashlib.sha256()
    for path in closure_files(study, root):
        h.update(f"{path.relative_to(root).as_posix()}\0".encode())
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


#: the fields of a study config that say where its cases run, never part of a record's key
WHERE_CASES_RUN = ("jobs", "scheduler")


def config_digest(config, leave_out=()) -> str:
    """:func:`settings_digest` of a study config's fields but ``leave_out`` (the fields that
    only pick which cases are planned) and :data:`WHERE_CASES_RUN`."""
    d = dataclasses.asdict(config)
    for k in (*leave_out, *WHERE_CASES_RUN):
        d.pop(k)
    return settings_digest(d)


def settings_digest(settings) -> str:
    """sha256 (16 hex digits) of JSON-ready settings (a dict of a config's fields): the key a
    record carries so that a rerun reuses it only under the same settings."""
    from solvers.json_data import jsonable

    return hashlib.sha256(json.dumps(jsonable(settings), sort_keys=True).encode()).hexdigest()[:16]


def file_digest(path) -> str:
    """sha256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
