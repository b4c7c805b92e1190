"""Shared test helpers."""
import pytest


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
