"""The web's checks of what it is given, at their edges: the serve command's refusals in full
(the option, its value, the valid range and what the number counts), and a redesign's length
bounds taken by the page exactly where ``ankle-design patients`` takes them."""
import pytest

from ankle_design.web.fields import FieldError, check_field
from studies.patients import one_patient_options

WOMAN = {"height_m": 1.55, "mass_kg": 50, "sex": "female", "plantar_deg": 20, "dorsi_deg": 15,
         "strength_fraction": 0.5}


@pytest.mark.parametrize("argv, line", [
    (["--port", "70000"], "--port = 70000: expected a whole number in 0..65535 (TCP port)"),
    (["--port", "-1"], "--port = -1: expected a whole number in 0..65535 (TCP port)"),
    (["--workers", "0"], "--workers = 0: expected a whole number in 1..64 (worker processes)"),
    (["--workers", "65"], "--workers = 65: expected a whole number in 1..64 (worker processes)"),
    (["--threads", "257"], "--threads = 257: expected a whole number in 1..256 (request threads)"),
], ids=["port-above", "port-below", "workers-below", "workers-above", "threads-above"])
def test_the_serve_command_says_the_valid_range_of_a_count_and_what_it_counts(argv, line, capsys, assert_cli_error,
                                                                             monkeypatch):
    from studies import cli

    monkeypatch.delenv("ANKLE_DESIGN_TOKEN", raising=False)
    code = cli.main(["serve", *argv])
    out, err = capsys.readouterr()
    assert_cli_error(code, out, err, "serve")
    assert line in err, err


@pytest.mark.parametrize("bounds, taken", [([0.5, 400], True), ([1e-6, 400], True), ([0, 400], False),
                                           ([-0.5, 400], False)])
def test_a_redesigns_length_bounds_are_taken_where_the_command_line_takes_them(bounds, taken):
    """The command line's rule: the lowest length bound in (0, 2000] mm (ProblemConfig)."""
    try:
        one_patient_options({**WOMAN, "redesign": True, "bounds_mm": bounds})
        cli_takes = True
    except ValueError as exc:
        cli_takes = False
        assert "lower_mm" in str(exc)
    assert cli_takes is taken
    if taken:
        assert check_field("bounds_mm", bounds) == [float(b) for b in bounds]
    else:
        with pytest.raises(FieldError, match="more than 0 and at most 2000 mm"):
            check_field("bounds_mm", bounds)


def test_the_access_log_names_a_found_asset_and_only_the_pattern_of_a_path_that_names_nothing(caplog):
    """A found asset is logged by its path; a missing one by its route's pattern, never by the
    name a client typed (it may hold anything: a patient's name)."""
    import logging

    from ankle_design.web.app import WebSettings, create_app

    client = create_app(WebSettings(), pool=None).test_client()  # no computation: no workers
    with caplog.at_level(logging.INFO, logger="ankle_design.web.access"):
        assert client.get("/static/common.js").status_code == 200
        assert client.get("/static/Jane-Doe-1961.js").status_code == 404
    lines = [r.getMessage() for r in caplog.records if r.name == "ankle_design.web.access"]
    assert lines[0].startswith("GET /static/common.js 200 ")
    assert lines[1].startswith("GET /static/<path:filename> 404 ") and "Jane" not in caplog.text
