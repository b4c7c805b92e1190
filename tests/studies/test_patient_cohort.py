"""The patient cohort on the study engine (`ankle-design patients --cohort`): one record per
block of patients, each row the one-patient check of the same patient, the same records on
every executor (this process, a process pool, a real distributed.LocalCluster), and a run
killed with SIGKILL that, rerun, ends with the very patients.json of an uninterrupted run."""
from __future__ import annotations

import csv
import io
import json
import random
import subprocess
import sys
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from formulation.patient import LoadModel, Patient, check_device
from studies import engine
from studies.patients import cohort as patient_cohort
from studies.cli import main
from studies.patients.cohort import CohortStudyConfig
from studies.patients.rows import CHECK_POINTS, check_summary
from kill_run import kill_after
from table_cells import table_cells

HEADER = "id,sex,height_m,mass_kg,plantar_deg,dorsi_deg,strength_fraction"


def _patients(n: int, seed: int = 0) -> tuple:
    r = random.Random(seed)
    return tuple((f"p{i:04d}", Patient(height_m=round(r.uniform(1.45, 2.0), 3), mass_kg=round(r.uniform(40, 150), 1),
                                       sex=r.choice(["female", "male"]),
                                       plantarflexion_deg=round(r.uniform(20, 55), 1),
                                       dorsiflexion_deg=round(r.uniform(10, 35), 1),
                                       strength_fraction=round(r.uniform(0.2, 1.0), 2)))
                 for i in range(n))


def _csv(path: Path, patients) -> Path:
    lines = [HEADER] + [f"{pid},{p.sex},{p.height_m},{p.mass_kg},{p.plantarflexion_deg},{p.dorsiflexion_deg},"
                        f"{p.strength_fraction}" for pid, p in patients]
    path.write_text("\n".join(lines) + "\n")
    return path


def _comparable(out: Path, config) -> list:
    return [engine.comparable(r) for r in engine.iter_records(out, patient_cohort.plan(config))]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    config = CohortStudyConfig(patients=_patients(13), block_size=4, jobs=1)
    out = tmp_path_factory.mktemp("serial")
    return config, out, patient_cohort.run(config, out)


def test_blocks_cover_the_cohort_in_order(serial):
    config, _, run = serial
    cases = patient_cohort.plan(config)
    assert [len(c.patients) for c in cases] == [4, 4, 4, 1]
    assert [pid for c in cases for pid, _ in c.patients] == [pid for pid, _ in config.patients]
    assert [c.first for c in cases] == [0, 4, 8, 12]
    assert run.outcome.ran == 4 and run.outcome.reused == 0 and run.reused_patients == 0


def test_each_row_is_the_one_patient_check_of_that_patient(serial):
    config, _, run = serial
    rows = list(run.rows())
    assert [r["id"] for r in rows] == [pid for pid, _ in config.patients]
    for row, (pid, p) in zip(rows, config.patients):
        one = json.loads(json.dumps(check_summary(check_device(p, config.design(), LoadModel(), "window_centre",
                                                               CHECK_POINTS))))
        assert row == {"id": pid, **one}


def test_a_process_pool_and_a_dask_cluster_give_the_same_records(serial, tmp_path):
    import distributed  # the test extra installs it: never skipped

    config, out, _ = serial
    first = _comparable(out, config)
    pooled = patient_cohort.run(CohortStudyConfig(patients=config.patients, block_size=4, jobs=2), tmp_path / "pool")
    assert pooled.outcome.ran == 4 and _comparable(tmp_path / "pool", config) == first
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        clustered = patient_cohort.run(CohortStudyConfig(patients=config.patients, block_size=4,
                                                         scheduler=cluster.scheduler_address), tmp_path / "dask")
    assert clustered.outcome.ran == 4 and _comparable(tmp_path / "dask", config) == first


def test_a_rerun_reuses_every_block_and_the_records_keep_no_patients_in_their_config(serial):
    config, out, _ = serial
    again = patient_cohort.run(config, out)
    assert again.outcome.ran == 0 and again.outcome.reused == 4 and again.reused_patients == 13
    record = next(engine.iter_records(out, patient_cohort.plan(config)))
    assert record["config"]["patients"] == [] and len(record["case"]["patients"]) == 4


def test_another_device_runs_every_block_again(serial, tmp_path):
    import shutil

    config, out, _ = serial
    shutil.copytree(out, tmp_path / "o")
    other = CohortStudyConfig(patients=config.patients, block_size=4, design_mm=(280.0, 100.0, 235.0, 164.0))
    assert patient_cohort.run(other, tmp_path / "o").outcome.ran == 4


def test_streamed_json_is_the_text_json_dumps_gives(serial):
    rows = list(serial[2].rows())
    buf = io.StringIO()
    patient_cohort._json_array(iter(rows), buf)
    assert buf.getvalue() == json.dumps(rows, indent=1)
    empty = io.StringIO()
    patient_cohort._json_array(iter(()), empty)
    assert empty.getvalue() == json.dumps([], indent=1)
    printed = io.StringIO()
    with redirect_stdout(printed):
        patient_cohort.print_json_rows(iter(rows))
    assert printed.getvalue() == json.dumps(rows) + "\n"


def test_a_cohort_too_large_to_list_gets_its_verdict_counts(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(patient_cohort, "TEX_MAX_ROWS", 5)
    # eight random patients (ankle windows under the 79.7 deg swing) and two with the paper's 50/30 deg
    both = _patients(8, seed=3) + (("ok1", Patient(1.7, 70.0, "male")), ("ok2", Patient(1.6, 60.0, "female")))
    f = _csv(tmp_path / "c.csv", both)
    assert main(["patients", "--cohort", str(f), "--out", str(tmp_path / "o"), "--jobs", "1", "--block-size", "2",
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "... and 5 more patients" in text
    rows = list(csv.DictReader((tmp_path / "o" / "patients.csv").open()))
    assert len(rows) == 10
    table = table_cells((tmp_path / "o" / "patients.tex").read_text())
    assert table["header"][:3] == ["Verdict", "Pass", "Fail"]
    expected = []
    for verdict in ("torque", "stress", "range", "fit", "overall"):
        passed = sum(r[f"verdict_{verdict}"] == "pass" for r in rows)
        expected.append([verdict, str(passed), str(10 - passed), f"{100 * passed / 10:.1f}"])
    assert table["rows"] == expected
    assert 0 < int(table["rows"][-1][1]) < 10  # patients on both sides of the overall verdict


@pytest.mark.parametrize("argv, words", [
    (["--block-size", "0"], "--block-size = 0"),
    (["--jobs", "0"], "--jobs = 0"),
])
def test_bad_executor_options_exit_2(argv, words, tmp_path, capsys, assert_cli_error):
    f = _csv(tmp_path / "c.csv", _patients(2))
    code = main(["patients", "--cohort", str(f), "--out", str(tmp_path / "o"), *argv])
    out, err = capsys.readouterr()
    assert_cli_error(code, out, err, "patients")
    assert words in err
    assert not (tmp_path / "o").exists()  # bad input writes nothing


def _command(cohort: Path, out: Path) -> list:
    return [sys.executable, "-m", "studies.cli", "patients", "--cohort", str(cohort), "--out", str(out),
            "--jobs", "1", "--block-size", "3", "--no-progress", "--json"]


def test_sigkill_part_way_then_the_same_command_ends_with_the_uninterrupted_json(tmp_path):
    cohort = _csv(tmp_path / "c.csv", _patients(300, seed=5))  # 100 blocks: time to kill it part way
    whole = tmp_path / "whole"
    subprocess.run(_command(cohort, whole), check=True, capture_output=True, timeout=600)
    killed = tmp_path / "killed"
    records = killed / "records"

    def written():
        return [p for p in records.glob("*.json") if not p.name.startswith(".")] if records.is_dir() else []

    kill_after(_command(cohort, killed), written, 3, deadline_s=300, poll_s=0.02)
    finished = len(written())
    assert 3 <= finished < 100 and not (killed / "patients.json").exists()
    rerun = subprocess.run(_command(cohort, killed), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    reused = int(rerun.stderr.split("finished records of ")[1].split(" of ")[0])
    assert reused >= 3 * finished - 3  # the blocks written before the kill (one may have been mid-write)
    assert "of 300 patients" in rerun.stderr
    assert (killed / "patients.json").read_text() == (whole / "patients.json").read_text()
    assert (killed / "patients.csv").read_text() == (whole / "patients.csv").read_text()
    assert json.loads(rerun.stdout) == json.loads((whole / "patients.json").read_text())
    assert not [p for p in killed.rglob(".*") if p.is_file()]  # no temporary file left


def test_redesigned_blocks_are_the_same_in_this_process_and_on_a_pool(tmp_path):
    # each block warm-starts from its own previous patient only, so where it ran cannot matter
    patients = _patients(4, seed=11)
    config = CohortStudyConfig(patients=patients, redesign=True, points=90, block_size=2, jobs=1)
    here = patient_cohort.run(config, tmp_path / "here")
    pool = patient_cohort.run(CohortStudyConfig(patients=patients, redesign=True, points=90, block_size=2, jobs=2),
                              tmp_path / "pool")
    assert here.errors == pool.errors == []
    assert _comparable(tmp_path / "pool", config) == _comparable(tmp_path / "here", config)
    redesigned = [r["redesign"] for r in here.rows()]
    assert len(redesigned) == 4 and all(rd["success"] for rd in redesigned)


def test_the_sweep_runs_one_block_per_grid_row_and_a_rerun_reuses_them(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["patients", "--sweep", "--grid", "3", "--out", str(out), "--jobs", "1", "--no-progress"]
    assert main(argv) == 0
    records = sorted((out / "records").glob("*.json"))
    assert len(records) == 2 * 3  # two sexes x three masses, each row of three heights one block
    first = (out / "sweep.csv").read_text()
    stamps = [p.stat().st_mtime_ns for p in records]
    assert main(argv) == 0
    capsys.readouterr()
    assert [p.stat().st_mtime_ns for p in records] == stamps  # reused, not rewritten
    assert (out / "sweep.csv").read_text() == first
    rows = list(csv.DictReader(io.StringIO(first)))
    # each cell is the one-patient check of the patient at that height and mass
    cell = next(r for r in rows if r["sex"] == "male" and float(r["height_m"]) == 2.0 and float(r["mass_kg"]) == 150)
    one = check_device(Patient(height_m=2.0, mass_kg=150.0, sex="male"), None, LoadModel(), "window_centre",
                       CHECK_POINTS)
    assert float(cell["torque_margin"]) == pytest.approx(one.torque_margin, rel=1e-12)
