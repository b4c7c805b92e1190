"""Every example script runs in a subprocess and exits 0, writing only into its output folder;
the tour notebook executes with nbclient. All of it in well under a minute."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import nbclient
import nbformat
import pandas as pd
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCRIPTS = sorted(p.name for p in EXAMPLES.glob("*.py"))


def test_there_are_the_four_examples():
    assert {"target_sweep.py", "robustness_variant.py", "patient_cohort.py", "custom_objective.py"} <= set(SCRIPTS)


@pytest.mark.parametrize("script", SCRIPTS)
def test_example_runs(script, tmp_path):
    out, cwd = tmp_path / "out", tmp_path / "cwd"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), str(out)], cwd=cwd, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert any(out.iterdir()), "the example wrote nothing into its output folder"
    assert not any(cwd.iterdir()), "the example wrote outside its output folder"


def test_target_sweep_example_hits_each_target(tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / "target_sweep.py"), str(tmp_path)], check=True,
                   capture_output=True, timeout=120)
    df = pd.read_csv(tmp_path / "sweep.csv")
    assert df["success"].all()
    assert (df["rocker_range_deg"] - df["target_range_deg"]).abs().max() < 1e-6  # the requested swings
    assert (tmp_path / "sweep.png").stat().st_size > 0


def test_custom_objective_example_meets_its_own_constraints(tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / "custom_objective.py"), str(tmp_path)], check=True,
                   capture_output=True, timeout=120)
    r = json.loads((tmp_path / "custom.json").read_text())
    assert r["success"]
    assert r["lengths_mm"][2] <= 220.0 + 1e-6  # the custom coupler limit
    assert abs(r["rocker_range_deg"] - 80.0) < 1e-3
    lo, hi = r["transmission_angle_extremes_deg"]
    assert lo >= 30.0 - 1e-3 and hi <= 150.0 + 1e-3


def test_tour_notebook_executes(tmp_path):
    nb = nbformat.read(EXAMPLES / "tour.ipynb", as_version=4)
    env_before = os.environ.get("ANKLE_DESIGN_OUT")
    os.environ["ANKLE_DESIGN_OUT"] = str(tmp_path)  # the kernel inherits it
    try:
        nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                                resources={"metadata": {"path": str(tmp_path)}}).execute()
    finally:
        if env_before is None:
            os.environ.pop("ANKLE_DESIGN_OUT")
        else:
            os.environ["ANKLE_DESIGN_OUT"] = env_before
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
    assert (tmp_path / "paper_cycle.png").exists() and (tmp_path / "patient" / "patients.csv").exists()
