"""The web's checks of what it is given, at their edges: the serve command's refusals in full
(the option, its value, the valid range and what the number counts), and a redesign's length
bounds taken by the page exactly where ``ankle-design patients`` takes them."""
import pytest

from ankle_design.web.fields import FieldError, check_field
from studies.patients import one_patient_request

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
        one_patient_request({**WOMAN, "redesign": True, "bounds_mm": bounds})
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


@pytest.mark.parametrize("body, field, message", [
    ({"people": 99}, "people", "people = 99: expected a whole number in 100..20000"),
    ({"people": 20001}, "people", "people = 20001: expected a whole number in 100..20000"),
    ({"people": 100.0}, "people", "people = 100.0: expected a whole number in 100..20000"),
    ({"seed": -1}, "seed", "seed = -1: expected a whole number in 0..4294967295"),
    ({"seed": 2**32}, "seed", "seed = 4294967296: expected a whole number in 0..4294967295"),
    ({"design": [280, 104, 235, 164], "cohort_device": {}}, "cohort_device", "design and cohort_device: give one device"),
])
def test_the_accommodation_request_refuses_each_side_of_its_limits_saying_what_is_valid(body, field, message):
    """The share's request: 100 to 20 000 people (a seed is numpy's, 0 to 2**32 - 1), one device."""
    from ankle_design.web.inputs import InputError
    from ankle_design.web.population_share import accommodation_values

    with pytest.raises(InputError) as info:
        accommodation_values(body)
    e = info.value
    assert (e.status, e.field, e.message, e.value) == (422, field, message, body[field])


def test_the_accommodation_request_takes_its_limits_themselves():
    from ankle_design.web.population_share import accommodation_values

    for people, seed in ((100, 0), (20000, 2**32 - 1)):
        got = accommodation_values({"people": people, "seed": seed})
        assert (got["people"], got["seed"]) == (people, seed)
        assert got["settings_mm"] == ((280.0, 104.0, 235.0, 164.0),)  # the paper's device by default


@pytest.mark.parametrize("host", ["127.0.0.1:8000", "example.org", ""])
def test_an_origin_of_null_is_refused_whatever_the_host(host):
    """A page of no site (a sandboxed frame, a file) posts with Origin null; it is refused even
    where the Host header is empty, whose host part an Origin's empty netloc would match."""
    from ankle_design.web.auth import cross_origin

    assert cross_origin("POST", {"Origin": "null"}, host) == f"Origin 'null' is not this server ({host})"
    if host:
        assert cross_origin("POST", {"Origin": f"http://{host}"}, host) is None  # this server's own page


@pytest.mark.parametrize("extra, field, label", [({"redesign": True}, "redesign", "Also design a device for this patient"),
                                                 ({"design": [280, 104, 235, 164]}, "design", "Custom lengths (mm)")])
def test_a_cohort_device_is_checked_as_it_is_never_with_a_device_of_its_own(extra, field, label):
    """On a cohort device the crank holes are the devices checked: a redesign or other lengths
    with it are refused naming that field, before any work."""
    from ankle_design.web.inputs import InputError, cohort_device_values

    device = {"common_mm": {"ground": 284.74, "coupler": 300.0, "rocker": 155.89}, "cranks_mm": [50.0, 67.68]}
    with pytest.raises(InputError) as info:
        cohort_device_values({**WOMAN, **extra, "cohort_device": device})
    e = info.value
    assert (e.status, e.field, e.value) == (422, field, extra[field])
    assert e.message == f"{label}: not with a cohort device (its crank holes are the devices checked)"


def _upload(data: bytes):
    import io

    from werkzeug.datastructures import FileStorage, MultiDict

    from ankle_design.web.cohort_upload import cohort_patients

    return cohort_patients(MultiDict({"file": FileStorage(io.BytesIO(data), "cohort.csv")}), MultiDict(), 500)


def test_a_cohort_file_with_two_bad_rows_names_both_and_one_bad_row_alone():
    """Rows 2 and 4 (a 9 m height, outside 0.5-2.6 m, and a sex that is neither) are both
    named, each as its own error; a file with one bad row names that row without a count."""
    from ankle_design.web.inputs import InputError

    with pytest.raises(InputError) as info:
        _upload(b"id,sex,height_m,mass_kg\na,female,9,50\nb,male,1.7,70\nc,robot,1.7,70\n")
    e = info.value
    assert (e.status, e.field) == (422, "file")
    assert e.message.startswith("Cohort CSV file: 2 bad rows: row 2, column height_m")
    assert "; row 4, column sex = 'robot'" in e.message
    assert [x.message.split(",")[0] for x in e.errors] == ["Cohort CSV file: row 2", "Cohort CSV file: row 4"]
    with pytest.raises(InputError) as info:
        _upload(b"id,sex,height_m,mass_kg\na,female,1.6,50\nc,robot,1.7,70\n")
    assert info.value.message.startswith("Cohort CSV file: row 3, column sex = 'robot'")
    assert len(info.value.errors) == 1


def test_ankle_limits_not_measured_need_the_age_for_the_norm_and_nothing_else():
    """Not measured, the limits are the published norm of the sex and age band: the age is
    then required (and only then), the limits not."""
    from ankle_design.web.patient_request import RequestRefused, read_patient

    body = {"height_m": 1.55, "mass_kg": 50, "sex": "female", "strength_fraction": 0.5,
            "ankle_limits": "not_measured"}
    with pytest.raises(RequestRefused) as info:
        read_patient(body)
    assert [(x.field, x.message) for x in info.value.errors] == [("age_years", "Age (years): missing.")]
    assert read_patient({**body, "age_years": 45}).values["plantar_deg"] > 0  # Soucie et al. 2011: ages 20-69


@pytest.mark.parametrize("given, environment", [("short", None), (None, "short")], ids=["option", "environment"])
def test_a_short_token_is_refused_before_the_server_binds_from_the_option_or_the_environment(given, environment,
                                                                                             monkeypatch):
    """``serve``'s token comes from --token, else $ANKLE_DESIGN_TOKEN; either way a token of
    fewer than 16 characters is refused before a port is bound. (``prepare`` only binds, it
    never serves, so this test cannot hang where the refusal is lost.)"""
    import argparse

    from ankle_design.web import command
    from studies.validate import UsageError

    monkeypatch.delenv("ANKLE_DESIGN_TOKEN", raising=False)
    if environment is not None:
        monkeypatch.setenv("ANKLE_DESIGN_TOKEN", environment)
    args = argparse.Namespace(host="127.0.0.1", port=0, workers=1, threads=1, time_limit_s=30.0, token=given)
    with pytest.raises(UsageError, match="^--token: 5 characters; expected at least 16"):
        prepared = command.prepare(args)
        prepared.server.close()
