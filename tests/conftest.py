"""Shared test helpers, and the hypothesis profile every property test runs under. The
tests are in one folder per layer: formulation/, solvers/, studies/ (the studies, the
engine, the report and the build), web/ and project/ (the README, the citation, the
examples, the start-up time, the public API); helpers shared by several sit here.

Profiles (``ANKLE_HYPOTHESIS_PROFILE`` picks one; otherwise ``ci`` when the ``CI``
environment variable is set, as on CI, else ``dev``):

* ``ci``: ``derandomize=True`` and no example database, so every machine draws the same
  examples and a green CI means the same thing on every clone;
* ``dev``: random draws, so local runs keep exploring. Each run draws one seed (unless
  ``--hypothesis-seed`` is given) and prints it at the end, ``hypothesis: profile 'dev',
  seed N``; ``--hypothesis-seed=N`` repeats that run's draws. A failure also prints a
  ``@reproduce_failure`` blob.
"""
import os
import random
import sys
from pathlib import Path

import pytest
from hypothesis import settings

#: the tests are grouped in folders by the layer they test; a test may import another's
#: helpers (test_de uses test_population's edge lengths), so every folder is importable
LAYERS = ("formulation", "solvers", "studies", "web", "project")
for _layer in LAYERS:
    sys.path.insert(0, str(Path(__file__).resolve().parent / _layer))

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)


def hypothesis_profile_name() -> str:
    explicit = os.environ.get("ANKLE_HYPOTHESIS_PROFILE")
    if explicit:
        return explicit
    return "ci" if os.environ.get("CI", "").lower() not in ("", "0", "false") else "dev"


# Loaded here, before any test module builds its own settings(...) objects, which inherit
# the profile's derandomize/database values.
settings.load_profile(hypothesis_profile_name())


def _seed_text(config) -> str:
    if settings.default.derandomize:
        return "derandomized (examples fixed by each test's name)"
    return f"seed {config.getoption('--hypothesis-seed')} (rerun: --hypothesis-seed=" \
           f"{config.getoption('--hypothesis-seed')})"


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    # Before hypothesis' own pytest_configure reads the option: a seed for every random
    # run, so that the run can be repeated from the line printed at its end.
    if not settings.default.derandomize and config.getoption("--hypothesis-seed") is None:
        config.option.hypothesis_seed = str(random.SystemRandom().randrange(2**32))
    # xdist (3.7 on) sends the groups with the most tests first; keep the order set by
    # pytest_collection_modifyitems, the longest first
    if getattr(config.option, "loadscopereorder", None):
        config.option.loadscopereorder = False


#: Where the default run's wall time goes is the two workers' share of the work, so tests are
#: grouped for xdist (``--dist loadgroup``) by what they share, not by file: the tests that read
#: one of the project's module-, class- or session-scoped fixtures (a browser, a live server, a
#: CasADi build, the session's quick reproduce run) run on one worker, so that it is built once;
#: every other test is a work unit of its own, which either worker takes when it is free.
TESTS_DIR = Path(__file__).resolve().parent

#: The groups and tests to start first, longest first (BENCHMARKS.md "The test suite" has their
#: seconds): a long unit started last keeps one worker busy while the other has nothing left.
#: The rest keep their collection order. A name here that no longer exists costs nothing.
LONGEST_FIRST = (
    "quick_run",  # `reproduce --quick` once, then its 37 tests, among them a killed and resumed job
    "tests/web/test_web_pages.py",
    "tests/studies/test_build_cad.py",
    "tests/web/test_web_browser.py",
    "tests/studies/test_guard_exit_codes.py::test_the_exit_code_of_every_study_command[sweep-redesign-fails]",
    "tests/studies/test_tolerance_engine.py::test_sigkill_part_way",
    "tests/studies/test_robustness.py::test_sigkill_part_way",
    "tests/studies/test_build_json.py",
    "tests/studies/test_patients.py::test_sweep_with_redesign",
    "tests/studies/test_engine.py",
    "tests/project/test_api.py",
    "tests/solvers/test_verify_fast.py",
)


def _shared_fixtures(item) -> set:
    """The project's fixtures wider than one test that ``item`` reads (tests/ only: pytest's
    own session fixtures, tmp_path_factory and the like, are cheap and shared by all)."""
    info = getattr(item, "_fixtureinfo", None)  # None for an item that is not a test function
    names = set()
    for name, defs in (info.name2fixturedefs.items() if info is not None else ()):
        fixture = defs[-1]
        code = getattr(fixture.func, "__code__", None)
        if fixture.scope != "function" and code is not None and TESTS_DIR in Path(code.co_filename).parents:
            names.add(name if fixture.scope == "session" else f"{item.path.name}:{name}")
    return names


def xdist_group_of(item) -> str | None:
    """The item's xdist group: "quick_run" for the tests of the session's quick run; its file
    for a test that reads a module- or class-scoped fixture of the project; None (a unit of its
    own) for the rest."""
    shared = _shared_fixtures(item)
    if "quick_run" in shared:
        return "quick_run"
    return item.path.relative_to(TESTS_DIR.parent).as_posix() if shared else None


def _start_rank(group: str | None, nodeid: str) -> int:
    for rank, name in enumerate(LONGEST_FIRST):
        if group == name or nodeid.startswith(name):
            return rank
    return len(LONGEST_FIRST)


def pytest_collection_modifyitems(config, items):
    groups = {}
    for item in items:
        group = xdist_group_of(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
        groups[item.nodeid] = group
    # a group starts at the rank of its earliest-ranked test; the same order on every worker
    rank_of_group = {}
    for item in items:
        group = groups[item.nodeid]
        if group is not None:
            rank_of_group[group] = min(rank_of_group.get(group, len(LONGEST_FIRST)), _start_rank(group, item.nodeid))
    position = {item.nodeid: k for k, item in enumerate(items)}
    items.sort(key=lambda item: (rank_of_group[groups[item.nodeid]] if groups[item.nodeid] is not None
                                 else _start_rank(None, item.nodeid), position[item.nodeid]))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    terminalreporter.write_line(f"hypothesis: profile {hypothesis_profile_name()!r}, {_seed_text(config)}")


def pytest_report_header(config):
    import casadi
    import numpy
    import scipy

    current = settings.default
    return [f"hypothesis profile {hypothesis_profile_name()!r}: derandomize={current.derandomize}, "
            f"database={current.database!r}",
            f"casadi {casadi.__version__}, numpy {numpy.__version__}, scipy {scipy.__version__}"]


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """One `ankle-design reproduce --quick` run for the session: (out dir, exit code, summary).
    Tests that change its files work on a copy."""
    import json

    from studies import cli

    out = tmp_path_factory.mktemp("reproduce") / "results"
    code = cli.main(["reproduce", "--quick", "--out", str(out), "--no-progress"])
    summary = json.loads((out / "summary.json").read_text())
    return out, code, summary


@pytest.fixture
def assert_cli_error():
    """Check a CLI run refused its input the way users are promised: exit code 2, nothing on
    stdout, one line on stderr naming the command, no traceback."""
    def check(code, out, err, command):
        assert code == 2
        assert out == ""
        assert "Traceback" not in err
        assert err.endswith("\n") and err.count("\n") == 1, err  # one line, no usage block
        assert err.startswith(f"ankle-design {command}: error: ")
    return check
