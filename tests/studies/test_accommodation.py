"""`ankle-design accommodation` end to end, checked independently of the code under test.

* The share fitted recomputed from people.csv, and its Wilson interval as the roots of the
  interval's defining quadratic; the groups add up to the whole.
* A random sample of people recomputed by hand: the load from the documented rule
  (Winter's 0.0145 + 0.0465 of body mass times g; r_E = de Leva's 0.4415 / 0.4014 of the
  ANSUR II foot length 30.1 + 0.1373 H / 18.5 + 0.1399 H mm), the crank torque by the 9 x 9
  statics of eq (13) at angles of the printed kinematics (formulation.kinematics.paper_form)
  and the chain's 11/33, the swing from the closed-form dead centres (tests/independent.py)
  against the window P + D and the use criterion 0.8 (P + D).
* The same records, people.csv and summary from this process, from two worker processes and
  from a real distributed.LocalCluster.
* A rerun after records went missing or were cut off redoes only those blocks; a real SIGKILL
  of a real subprocess part way, and the same command then ends with the outputs of an
  uninterrupted run.
* Bad input: one line on stderr naming the option, exit code 2, nothing written.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import independent as ind
from kill_run import kill_after
from formulation.design import Design, LinkLengths
from formulation.kinematics import paper_form
from formulation.patient import LoadModel, Patient, check_device
from formulation.statics import equilibrium_system, solve_equilibrium
from studies import engine
from studies.accommodation import AccommodationConfig, run, summary, write_people_csv
from studies.cli import main

PAPER_MM = (280.0, 104.0, 235.0, 164.0)
G = 9.80665
ANSUR = {"male": (30.1, 0.1373), "female": (18.5, 0.1399)}
COM = {"male": 0.4415, "female": 0.4014}
HEALTHY = {"male": 71.0, "female": 33.0}
Z95 = 1.959963984540054
ROOT = Path(__file__).resolve().parents[2]
ARGS = ["--people", "400", "--seed", "21", "--block-size", "150", "--paretic", "early", "--no-progress",
        "--no-figures"]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("acc") / "serial"
    assert main(["accommodation", *ARGS, "--jobs", "1", "--out", str(out)]) == 0
    with open(out / "people.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return out, rows, json.loads((out / "accommodation.json").read_text())


SHORT_CRANK_MM = (280.0, 75.0, 235.0, 164.0)  # a 54.5 deg swing: both edges fall where people are dense


@pytest.fixture(scope="module")
def short_crank(tmp_path_factory):
    out = tmp_path_factory.mktemp("acc") / "short"
    assert main(["accommodation", *ARGS, "--design", *map(str, SHORT_CRANK_MM), "--out", str(out)]) == 0
    with open(out / "people.csv", newline="") as fh:
        return out, list(csv.DictReader(fh))


def test_the_share_recomputed_from_people_csv_is_the_reported_one(serial):
    _, rows, s = serial
    n, k = len(rows), sum(r["fitted"] == "pass" for r in rows)
    assert (s["people"], s["fitted"]) == (n, k) == (400, s["fitted"])
    assert s["share_fitted"] == k / n
    for end in s["share_ci95"]:  # the interval's ends solve (p - p_hat)^2 = z^2 p (1 - p) / n
        assert (end - k / n) ** 2 == pytest.approx(Z95 ** 2 * end * (1 - end) / n, rel=1e-9)
    for v, d in s["by_verdict"].items():
        assert d["failed"] == sum(r[v] == "fail" for r in rows)
    assert sum(g["people"] for g in s["by_group"]) == n and sum(g["fitted"] for g in s["by_group"]) == k
    for g in s["by_group"]:
        mine = [r for r in rows if (r["sex"], r["age_band"]) == (g["sex"], g["age_band"])]
        assert g["fitted"] == sum(r["fitted"] == "pass" for r in mine) and g["people"] == len(mine)
    assert 0 < k < n  # the paper's 79.7 deg fits some people, not all
    assert not list(serial[0].glob("*.png")) and not list(serial[0].glob("*.pdf"))  # --no-figures


def _hand_torque_nm(lengths_mm, force_n, arm_m, points=3600):
    r1, r2, r3, r4 = (v / 1000.0 for v in lengths_mm)
    theta2 = np.arange(points) * (2 * np.pi / points)
    k = paper_form(r1, r2, r3, r4, theta2)
    x = solve_equilibrium(*equilibrium_system(r2, r3, r4, theta2, k["theta3"], k["theta4"], 0.0, -force_n, arm_m))
    return float(np.max(np.abs(x[:, 8]))) * 11.0 / 33.0
@pytest.mark.parametrize("device", ["paper", "short crank"])
def test_sampled_people_verdicts_recomputed_by_hand(serial, short_crank, device):
    lengths_mm, people = (PAPER_MM, serial[1]) if device == "paper" else (SHORT_CRANK_MM, short_crank[1])
    rng = np.random.default_rng(4)
    swing = math.degrees(ind.rocker_range_rad(*(v / 1000.0 for v in lengths_mm)))
    rows = [people[i] for i in rng.choice(len(people), 25, replace=False)]
    fitted = [r for r in people if r["fitted"] == "pass"]
    rows += fitted[:5]  # people the device fits, too (about one in ten on the paper's)
    rom = lambda r: float(r["plantarflexion_deg"]) + float(r["dorsiflexion_deg"])  # noqa: E731
    rows += sorted(people, key=lambda r: abs(rom(r) - swing))[:6]  # the range verdict's edge
    rows += sorted(people, key=lambda r: abs(0.8 * rom(r) - swing))[:6]  # the use verdict's edge
    assert fitted
    for r in rows:
        sex, h, m = r["sex"], float(r["height_m"]), float(r["mass_kg"])
        p, d, frac = float(r["plantarflexion_deg"]), float(r["dorsiflexion_deg"]), float(r["strength_fraction"])
        force = (0.0145 + 0.0465) * m * G
        arm = COM[sex] * (ANSUR[sex][0] + ANSUR[sex][1] * 1000.0 * h) / 1000.0
        assert float(r["load_n"]) == pytest.approx(force, rel=1e-12)
        assert float(r["load_arm_mm"]) == pytest.approx(1000.0 * arm, rel=1e-12)
        hand = _hand_torque_nm(lengths_mm, force, arm)
        assert float(r["s1_hand_torque_nm"]) == pytest.approx(hand, rel=1e-9)
        verdict = {"torque": hand <= HEALTHY[sex] * frac, "range": swing <= p + d, "use": swing >= 0.8 * (p + d),
                   "fit": arm <= lengths_mm[3] / 1000.0, "stress": check_device(
                       Patient(h, m, sex, p, d, strength_fraction=frac), Design(lengths=LinkLengths.from_mm(
                           *lengths_mm)), model=LoadModel(foot_length="ansur"))
                   .verdict["stress"] == "pass"}
        for v, ok in verdict.items():
            assert r[v] == ("pass" if ok else "fail"), (r["id"], v)
        assert r["fitted"] == ("pass" if all(verdict.values()) else "fail")
        assert 0.37 <= frac <= 0.43


def _comparable_records(out_dir: Path) -> dict:
    return {p.name: engine.comparable(json.loads(p.read_text())) for p in sorted((out_dir / "records").glob("*.json"))}


def test_the_same_records_in_this_process_and_on_two_workers(serial, tmp_path):
    config = AccommodationConfig(people=400, seed=21, block_size=150, paretic="early", jobs=2)
    pool = run(config, tmp_path / "pool")
    assert pool.outcome.ran == 3 and not pool.failed
    here = _comparable_records(serial[0])
    assert set(here) == {f"{c.name}.json" for c in pool.cases}
    assert _comparable_records(tmp_path / "pool") == here
    assert summary(pool) == json.loads((serial[0] / "accommodation.json").read_text())


def test_a_dask_local_cluster_gives_the_same_records_and_people(serial, tmp_path):
    import distributed  # the test extra installs it: never skipped

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        config = AccommodationConfig(people=400, seed=21, block_size=150, paretic="early",
                                     scheduler=cluster.scheduler_address)
        clustered = run(config, tmp_path / "dask")
    assert clustered.outcome.ran == 3 and not clustered.failed
    assert _comparable_records(tmp_path / "dask") == _comparable_records(serial[0])
    write_people_csv(clustered)
    assert (tmp_path / "dask" / "people.csv").read_bytes() == (serial[0] / "people.csv").read_bytes()
    assert summary(clustered) == json.loads((serial[0] / "accommodation.json").read_text())


KILL_ARGS = ["--people", "3000", "--block-size", "30", "--seed", "8", "--jobs", "1", "--no-progress", "--json",
             "--no-figures"]


def test_sigkill_part_way_then_the_same_command_ends_with_the_uninterrupted_outputs(tmp_path):
    whole = tmp_path / "whole"
    acc = run(AccommodationConfig(people=3000, block_size=30, seed=8), whole)
    write_people_csv(acc)
    killed = tmp_path / "killed"
    command = [sys.executable, "-m", "studies.cli", "accommodation", *KILL_ARGS, "--out", str(killed)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    records = killed / "records"

    def written():
        return [p for p in records.glob("*.json") if not p.name.startswith(".")] if records.is_dir() else []

    assert kill_after(command, written, 3, deadline_s=120, cwd=ROOT, env=env) == -signal.SIGKILL
    finished = len(written())
    assert 3 <= finished < 100 and not (killed / "people.csv").exists()
    rerun = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    reused = int(rerun.stderr.split("finished records of ")[1].split(" of ")[0])
    assert reused >= 30 * (finished - 1)  # every record written before the kill (one may have been mid-write)
    assert (killed / "people.csv").read_text() == (whole / "people.csv").read_text()
    assert json.loads(rerun.stdout) == summary(acc)
    assert not [p for p in killed.rglob(".*") if p.is_file()]  # no temporary file left


def test_a_rerun_redoes_only_the_missing_and_cut_off_blocks(tmp_path):
    config = AccommodationConfig(people=500, block_size=100, seed=2)
    first = run(config, tmp_path)
    whole = summary(first)
    names = sorted((tmp_path / "records").glob("*.json"))
    names[1].unlink()
    names[3].write_text(names[3].read_text()[:200])  # a record cut off mid-write
    again = run(config, tmp_path)
    assert (again.outcome.ran, again.reused_people) == (2, 300)
    assert summary(again) == whole


@pytest.mark.parametrize("argv, names", [
    (["--people", "0"], "--people"),
    (["--seed", "-1"], "--seed"),
    (["--use-fraction", "1.5"], "--use-fraction"),
    (["--strength-fraction", "0"], "--strength-fraction"),
    (["--design", "280", "150", "235", "164"], "--design"),
    (["--settings-deg", "60", "170"], "--settings-deg"),
    (["--settings-deg", "60", "60"], "--settings-deg"),
    (["--optimize-settings", "9"], "--optimize-settings"),
    (["--candidate-step-deg", "nan"], "--candidate-step-deg"),
    (["--min-hole-spacing-mm", "-1"], "--min-hole-spacing-mm"),
    (["--end-margin-deg", "25"], "--end-margin-deg"),
    (["--pd-correlation", "1.5"], "--pd-correlation"),
    (["--uncertainty-draws", "5"], "--uncertainty-draws"),
    (["--uncertainty-seed", "-3"], "--uncertainty-seed"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, argv, names):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) if "nan" in argv else _no_exit():
        code = main(["accommodation", *argv, "--out", str(out), "--no-progress"])
        assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and names in err, err
    assert not out.exists()


class _no_exit:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


SOUCIE_ROM = {("female", "20-44"): (13.8, 62.1), ("male", "20-44"): (12.7, 54.6),
              ("female", "45-69"): (11.6, 56.5), ("male", "45-69"): (11.9, 49.4)}


def _closed_form_share(swing_deg: float, use_fraction: float = 0.8) -> float:
    """The paper's device fits a person iff swing <= P + D <= swing / use_fraction (torque, stress
    and fit pass at these sizes): with P, D normal (Soucie's means, Boone & Azen's 5.9 / 4.1 deg),
    P + D is normal with SD sqrt(4.1^2 + 5.9^2); a quarter of the people in each sex and band."""
    from statistics import NormalDist

    sd = math.hypot(4.1, 5.9)
    return sum(NormalDist(d + p, sd).cdf(swing_deg / use_fraction) - NormalDist(d + p, sd).cdf(swing_deg)
               for d, p in SOUCIE_ROM.values()) / 4


def test_the_share_matches_the_closed_form_from_the_published_norms(serial):
    _, rows, s = serial
    swing = math.degrees(ind.rocker_range_rad(*(v / 1000.0 for v in PAPER_MM)))
    assert all(r[v] == "pass" for r in rows for v in ("torque", "stress", "fit"))
    p = _closed_form_share(swing)
    assert abs(s["share_fitted"] - p) <= 4.5 * math.sqrt(p * (1 - p) / s["people"])


@pytest.mark.slow
def test_100000_people_in_minutes_on_two_processes_and_the_closed_form_share(tmp_path):
    t0 = time.perf_counter()
    acc = run(AccommodationConfig(people=100_000, seed=0, jobs=2), tmp_path)
    s = summary(acc)
    assert time.perf_counter() - t0 < 300 and s["people"] == 100_000
    swing = math.degrees(ind.rocker_range_rad(*(v / 1000.0 for v in PAPER_MM)))
    p = _closed_form_share(swing)
    assert abs(s["share_fitted"] - p) <= 4.5 * math.sqrt(p * (1 - p) / s["people"]), (s["share_fitted"], p)


def test_an_optimised_device_in_json_as_build_reads_it(tmp_path, capsys):
    """The keys ``build --from-json`` reads (device.settings[].lengths_mm, optimized.common_mm and
    each k's cranks), the holes at least the build's minimum apart, and the figures written."""
    from formulation.design import MIN_CRANK_HOLE_SPACING_MM

    out = tmp_path / "opt"
    capsys.readouterr()
    assert main(["accommodation", "--people", "300", "--seed", "4", "--optimize-settings", "3", "--candidate-step-deg",
                 "2", "--uncertainty-draws", "100", "--no-progress", "--json", "--out", str(out)]) == 0
    s = json.loads(capsys.readouterr().out)
    opt = s["optimized"]
    assert opt["common_mm"] == [280.0, 235.0, 164.0] and opt["min_hole_spacing_mm"] == MIN_CRANK_HOLE_SPACING_MM
    best = opt["rows"][-1]
    assert [st["lengths_mm"] for st in s["device"]["settings"]] == [[280.0, c, 235.0, 164.0] for c in best["cranks_mm"]]
    for row in opt["rows"]:
        assert len(row["cranks_mm"]) == len(row["swings_deg"]) <= row["k"]
        assert all(d >= MIN_CRANK_HOLE_SPACING_MM for d in np.diff(row["cranks_mm"]))
    assert s["uncertainty"]["share_ci95"][0] < s["uncertainty"]["share_ci95"][1]
    for name in ("people.csv", "accommodation.json", "settings.csv", "share_vs_swing.png", "left_out.pdf"):
        assert (out / name).stat().st_size > 0, name


def test_every_option_of_the_command_reaches_the_study(tmp_path):
    """Each option, at a value other than its default, is in the configuration the command
    runs (an option dropped on the way would leave the default in its place silently)."""
    from studies import cli
    from studies.accommodation import cli as acc_cli

    argv = ["accommodation", "--people", "50", "--seed", "3", "--sex", "female", "--age-band", "20-44",
            "--rom-sd", "roaas_andersson", "--paretic", "early", "--pd-correlation", "0.2",
            "--foot-length", "de_leva", "--mounting", "neutral", "--use-fraction", "0.7", "--end-margin-deg", "1",
            "--block-size", "7", "--jobs", "1", "--uncertainty-draws", "10", "--uncertainty-seed", "4",
            "--out", str(tmp_path / "out")]
    args = cli._parse(cli.build_parser("accommodation"), argv)
    args._argv = argv
    request, out = acc_cli.prepare(args)
    config, k, uncertainty = request.study, request.optimize_settings, request.uncertainty
    assert type(config).__name__ == "AccommodationConfig"  # the study's own config, what its records hold
    assert (config.people, config.seed, config.sex, config.age_band, config.rom_sd, config.paretic,
            config.pd_correlation, config.foot_length, config.mounting, config.use_fraction, config.end_margin_deg,
            config.block_size, config.jobs) == (50, 3, "female", "20-44", "roaas_andersson", "early", 0.2, "de_leva",
                                                "neutral", 0.7, 1.0, 7, 1)
    assert (uncertainty.draws, uncertainty.seed, k, out) == (10, 4, None, tmp_path / "out")
