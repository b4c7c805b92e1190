"""`ankle-design patients` generated from :class:`PatientsRequest`: the request refuses what the
command line refuses, each rule tried on both sides of its edge, the API naming the field and
the command line the option typed; a ``--config`` file, the options and the Python API give
the same request; the web's door (:func:`one_patient_request`) speaks the command line's words."""
import argparse
import json

import pytest

from studies import cli
from studies.config import ConfigError, load_config
from studies.patients import COMMAND, ONE_PATIENT_KEYS, PatientsRequest, one_patient_request
from studies.validate import UsageError

MAN = {"height_m": 1.7, "mass_kg": 70.0, "sex": "male"}
MAN_ARGV = ["--height-m", "1.7", "--mass-kg", "70", "--sex", "male"]


def _line(argv) -> str | None:
    """The command line's refusal of ``argv`` (its config and its own checks), or None."""
    args = cli.build_parser("patients").parse_args(["patients", *argv])
    try:
        COMMAND.config_from_args(args)
    except UsageError as exc:
        return str(exc)
    return None


#: (fields taken, the same fields refused, the field the API names, options refused, the option the line names)
RULES = [
    ({**MAN, "redesign": True, "time_ratio_bounds": (1.0, 1.05)}, {**MAN, "time_ratio_bounds": (1.0, 1.05)},
     "time_ratio_bounds", [*MAN_ARGV, "--time-ratio-bounds", "1", "1.05"], "--time-ratio-bounds: only with --redesign"),
    ({"percentiles": True, "settings_deg": (40.0,)}, {"sweep": True, "settings_deg": (40.0,)}, "settings_deg",
     ["--sweep", "--settings-deg", "40"], "--settings-deg: not with --sweep"),
    ({"cohort": "c.csv", "settings_deg": (40.0,)}, {"settings_deg": (40.0,)}, "settings_deg",
     ["--settings-deg", "40"], "--settings-deg: only with --cohort or --percentiles"),
    ({"percentiles": True, "settings_deg": (40.0, 60.0)}, {"percentiles": True, "settings_deg": (40.0, 40.0)},
     "settings_deg", ["--percentiles", "--settings-deg", "40", "40"], "--settings-deg = 40 40: a setting repeats"),
    ({"percentiles": True, "settings_deg": (179.9,)}, {"percentiles": True, "settings_deg": (180.0,)},
     "settings_deg", ["--percentiles", "--settings-deg", "180"], "--settings-deg = 180.0 deg: expected"),
    ({"sweep": True}, {"sweep": True, "height_m": 1.7}, "height_m", ["--sweep", "--height-m", "1.7"],
     "--height-m: one-patient options, not with"),
    ({**MAN, "plantar_deg": 149.5}, {**MAN, "plantar_deg": 150.0}, "plantar_deg", [*MAN_ARGV, "--plantar-deg", "150"],
     "--plantar-deg = 150.0 + dorsi_deg = 30.0: "),
    ({**MAN, "dorsi_deg": 129.5}, {**MAN, "dorsi_deg": 130.0}, "dorsi_deg", [*MAN_ARGV, "--dorsi-deg", "130"],
     "--dorsi-deg: plantar_deg = 50.0 + dorsi_deg = 130.0: "),
    ({"sweep": True, "heights_m": (1.5, 1.51)}, {"sweep": True, "heights_m": (1.5, 1.5)}, "heights_m",
     ["--sweep", "--heights-m", "1.5", "1.5"], "--heights-m = 1.5 1.5 m: expected LO < HI"),
    ({"bounds_mm": (1e-6, 300.0)}, {"bounds_mm": (0.0, 300.0)}, "lower_mm", ["--bounds-mm", "0", "300"],
     "--bounds-mm: ProblemConfig.lower_mm = 0.0"),
    ({"design": (280.0, 104.0, 235.0, 164.0)}, {"design": (100.0, 300.0, 100.0, 100.0)}, "design",
     ["--design", "100", "300", "100", "100"], "--design: not a crank-rocker"),
]


@pytest.mark.parametrize("taken, refused, field, argv, line", RULES,
                         ids=["time-ratio", "settings-sweep", "settings-no-cohort", "settings-repeat", "settings-180",
                              "one-patient-in-sweep", "ankle-sum-plantar", "ankle-sum-dorsi", "sweep-axis",
                              "bounds", "design"])
def test_each_rule_of_the_request_binds_at_its_edge_naming_the_field_and_the_option(taken, refused, field, argv,
                                                                                 line):
    PatientsRequest(**taken)
    with pytest.raises(ValueError) as api:
        PatientsRequest(**refused)
    assert field in str(api.value) and "--" not in str(api.value), str(api.value)
    got = _line(argv)
    assert got is not None and got.startswith(line), got


def test_two_modes_are_one_too_many_from_the_api_and_from_a_file_with_the_command_line(tmp_path):
    PatientsRequest(percentiles=True)
    with pytest.raises(ValueError, match="percentiles and sweep: one of them at a time"):
        PatientsRequest(percentiles=True, sweep=True)
    toml = tmp_path / "modes.toml"
    toml.write_text("percentiles = true\n")
    assert _line(["--config", str(toml)]) is None
    assert _line(["--config", str(toml), "--sweep"]).startswith("--percentiles and --sweep: one of them at a time")


def test_a_config_file_the_options_and_the_api_give_the_same_request(tmp_path):
    fields = {"height_m": 1.55, "mass_kg": 50.0, "sex": "female", "plantar_deg": 20.0, "dorsi_deg": 15.0,
              "strength_fraction": 0.5, "arm_torque_nm": 30.0, "design": (280.0, 104.0, 235.0, 160.0),
              "load_case": "foot", "masses": "de_leva", "strap_preload_n": 5.0, "mounting": "neutral",
              "redesign": True, "solver": "ipopt", "safety_fraction": 0.8, "bounds_mm": (60.0, 290.0),
              "time_ratio_bounds": (1.0, 1.2), "points": 90}
    assert set(fields) == set(ONE_PATIENT_KEYS)
    toml = tmp_path / "one.toml"
    toml.write_text("".join(f"{k} = {json.dumps(list(v) if isinstance(v, tuple) else v)}\n" for k, v in fields.items()))
    api = PatientsRequest(**fields)
    assert load_config(PatientsRequest, toml) == api
    argv = []
    for k, v in fields.items():
        flag = "--" + k.replace("_", "-")
        argv += [flag] if v is True else [flag, *map(str, v)] if isinstance(v, tuple) else [flag, str(v)]
    args = cli.build_parser("patients").parse_args(["patients", *argv])
    assert COMMAND.config_from_args(args) == api
    assert api.patient.available_arm_torque_nm == pytest.approx(0.5 * 30.0)  # strength x the arm torque given


def test_whole_numbers_and_lists_are_taken_as_floats_and_tuples():
    request = PatientsRequest(height_m=2, mass_kg=80, sex="male", design=[280, 104, 235, 164])
    assert request.design == (280.0, 104.0, 235.0, 164.0) and isinstance(request.mass_kg, float)
    with pytest.raises(ValueError, match="design = .*expected 4 finite numbers"):
        PatientsRequest(design=[280, 104, 235])
    with pytest.raises(ValueError, match="mass_kg = True: expected a finite number"):
        PatientsRequest(mass_kg=True)


@pytest.mark.parametrize("values, argv", [
    ({**MAN, "strength_fraction": 0}, [*MAN_ARGV, "--strength-fraction", "0"]),
    ({**MAN, "bounds_mm": [0, 300], "redesign": True}, [*MAN_ARGV, "--bounds-mm", "0", "300", "--redesign"]),
    ({**MAN, "time_ratio_bounds": [1, 1.05]}, [*MAN_ARGV, "--time-ratio-bounds", "1", "1.05"]),
    ({**MAN, "points": 5}, [*MAN_ARGV, "--points", "5"]),
    ({**MAN, "mass_kg": 401}, ["--height-m", "1.7", "--mass-kg", "401", "--sex", "male"]),
], ids=["strength", "bounds", "time-ratio", "points", "mass"])
def test_the_web_s_door_refuses_in_the_command_line_s_words(values, argv):
    with pytest.raises(UsageError) as web:
        one_patient_request(values)
    assert str(web.value) == _line(argv)


def test_the_web_s_door_takes_one_patient_s_fields_only():
    assert one_patient_request(MAN).patient.height_m == 1.7
    with pytest.raises(ConfigError, match="percentiles: unknown key; valid keys: height_m"):
        one_patient_request({**MAN, "percentiles": True})
    with pytest.raises(UsageError, match="one patient: expected height_m, mass_kg and sex"):
        one_patient_request({"height_m": 1.7})


def test_the_patients_options_are_the_request_s_fields():
    """Every option of the generated command but the generated ones sets a field."""
    parser = argparse.ArgumentParser(prog="t")
    COMMAND.add_arguments(parser)
    dests = {a.dest for a in parser._actions if a.option_strings} - {"help", "config", "json", "out", "no_progress",
                                                                     "scheduler_timeout"}
    assert dests == {f for f in PatientsRequest.__dataclass_fields__}
