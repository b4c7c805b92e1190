"""Shared test helpers, and the hypothesis profile every property test runs under.

Profiles (``ANKLE_HYPOTHESIS_PROFILE`` picks one; otherwise ``ci`` when the ``CI``
environment variable is set, as on CI, else ``dev``):

* ``ci``: ``derandomize=True`` and no example database, so every machine draws the same
  examples and a green CI means the same thing on every clone;
* ``dev``: random draws (hypothesis' defaults), so local runs keep exploring; a failure
  prints its seed (``--hypothesis-seed=N`` reruns it) and a ``@reproduce_failure`` blob.
"""
import os

import pytest
from hypothesis import settings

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


def pytest_report_header(config):
    import casadi
    import numpy
    import scipy

    current = settings.default
    return [f"hypothesis profile {hypothesis_profile_name()!r}: derandomize={current.derandomize}, "
            f"database={current.database!r}",
            f"casadi {casadi.__version__}, numpy {numpy.__version__}, scipy {scipy.__version__}"]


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
