"""Every study command's exit code, each from a real subprocess (``python -m studies.cli``)
whose inputs make the case: 0 done; 1 the command ran but some case failed (a redesign that
cannot succeed, a target no crank-rocker reaches, a solver stopped short, a section refused);
2 bad input (one line on stderr, nothing on stdout). A failing run still writes its files
and says on stderr, in one line, what failed.

The failing inputs, and why they fail: a 175 deg swing (no crank-rocker in the 100-300 mm box
swings that far); DE stopped after one generation; a design whose swing, driven to the
prototype's measured 84 deg, leaves the crank-rocker region (280/100/180/201 mm, its Grashof
margin 1 mm); an ankle window of 89 + 89 deg (a 160 deg target swing); a 170 deg setting of
the cohort device; the classical cell of a 179.9 deg swing at Q = 5 (IPOPT's iteration limit);
a report design with a 115 mm crank (its transmission angle, 44.6-163.5 deg, outside the build's
30-150 deg: refused before the build's layer-stack search, whose own refusal is test_build's).
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

PATIENTS_CSV = "id,sex,height_m,mass_kg,plantar_deg,dorsi_deg\nP1,female,1.55,52,40,20\nP2,male,1.80,90,50,30\n"
#: one patient whose ankle window (89 + 89 deg) no device in the box can swing through
STIFF_PATIENT = "P3,male,1.70,70,89,89\n"
IMPOSSIBLE_WINDOW = ["--height-m", "1.7", "--mass-kg", "70", "--sex", "male", "--plantar-deg", "89",
                     "--dorsi-deg", "89"]
QUICK = ["--no-progress", "--jobs", "1"]

#: (command line after ``ankle-design``, with {out} and {dir} filled in; the exit code; a text
#: stderr must hold)
CASES = {
    "optimize-done": (["optimize", "--solver", "sqp", "--starts", "1", "--points", "36", "--json"], 0, ""),
    "optimize-unreachable-target": (["optimize", "--target-range-deg", "175", "--starts", "1", "--points", "36",
                                     "--json"], 1, ""),
    "optimize-bad": (["optimize", "--points", "3"], 2, "--points"),
    "compare-de-stopped": (["compare", "--config", "{dir}/ipopt_and_de.toml", "--seeds", "1", "--objectives", "compact",
                            "--points", "36", "--starts", "1", "--de-maxiter", "1", "--out", "{out}", *QUICK], 1,
                           "rows without a verified design: 1 (compact/de)"),
    "compare-bad": (["compare", "--seeds", "0", "--out", "{out}"], 2, "--seeds"),
    "robustness-done": (["robustness", "--objectives", "compact", "--solvers", "ipopt", "--starts", "2",
                         "--points", "36", "--out", "{out}", *QUICK], 0, ""),
    "robustness-unreachable-target": (["robustness", "--objectives", "compact", "--solvers", "ipopt", "--starts",
                                       "2", "--points", "36", "--target-range-deg", "175", "--out", "{out}", *QUICK],
                                      1, "rows without a verified design: 1 (compact/ipopt/"),
    "robustness-bad": (["robustness", "--starts", "0", "--out", "{out}"], 2, "starts = 0"),
    "tolerance-done": (["tolerance", "--samples", "100", "--json"], 0, ""),
    "tolerance-identification-fails": (["tolerance", "--lengths", "280", "100", "180", "201", "--samples", "100",
                                        "--json"], 1, "identifications of a measured swing failed: 2"),
    "tolerance-bad": (["tolerance", "--samples", "0"], 2, "--samples"),
    "patient-done": (["patients", "--height-m", "1.7", "--mass-kg", "70", "--sex", "male", "--redesign", "--points",
                      "36", "--json"], 0, ""),
    "patient-redesign-fails": (["patients", *IMPOSSIBLE_WINDOW, "--redesign", "--points", "36", "--json"], 1, ""),
    "patient-bad": (["patients", "--height-m", "9", "--mass-kg", "70", "--sex", "male"], 2, "height"),
    "cohort-done": (["patients", "--cohort", "{dir}/ok.csv", "--redesign", "--points", "36", "--out", "{out}",
                     *QUICK], 0, ""),
    "cohort-redesign-fails": (["patients", "--cohort", "{dir}/stiff.csv", "--redesign", "--points", "36", "--out",
                               "{out}", *QUICK], 1, "a redesign did not end verified"),
    "cohort-bad": (["patients", "--cohort", "{dir}/missing.csv", "--out", "{out}"], 2, "missing.csv"),
    "percentiles-done": (["patients", "--percentiles", "--out", "{out}", *QUICK], 0, ""),
    "percentiles-redesign-fails": (["patients", "--percentiles", "--redesign", "--points", "36", "--bounds-mm", "200",
                                    "210", "--out", "{out}", *QUICK], 1, "a redesign did not end verified"),
    "sweep-done": (["patients", "--sweep", "--grid", "2", "--out", "{out}", *QUICK], 0, ""),
    "sweep-redesign-fails": (["patients", "--sweep", "--redesign", "--grid", "2", "--points", "8", "--plantar-deg",
                              "89", "--dorsi-deg", "89", "--out", "{out}", *QUICK], 1,
                             "8 redesigns of the sweep did not end verified"),
    "sweep-bad": (["patients", "--sweep", "--grid", "1", "--out", "{out}"], 2, "--grid"),
    "cohort-device-done": (["patients", "--cohort", "{dir}/ok.csv", "--settings-deg", "40", "60", "--points", "36",
                            "--out", "{out}", *QUICK], 0, ""),
    "cohort-device-fails": (["patients", "--cohort", "{dir}/ok.csv", "--settings-deg", "40", "170", "--points", "36",
                             "--out", "{out}", *QUICK], 1, "the cohort device did not end verified"),
    "cohort-device-bad": (["patients", "--cohort", "{dir}/ok.csv", "--settings-deg", "40", "40", "--out", "{out}"], 2,
                          "--settings-deg"),
    "classical-done": (["classical", "--swings-deg", "60", "--time-ratios", "1", "1.3", "--starts", "1", "--out",
                        "{out}", *QUICK], 0, ""),
    "classical-cell-unverified": (["classical", "--swings-deg", "179.9", "--time-ratios", "5", "--bounds-mm", "5",
                                   "2000", "--starts", "1", "--points", "8", "--out", "{out}", *QUICK], 1,
                                  "cells without a verified design: 1 (swing179.9-q5.0000-with-crank)"),
    "classical-bad": (["classical", "--time-ratios", "0.5", "--out", "{out}"], 2, "--time-ratios"),
    "accommodation-done": (["accommodation", "--people", "50", "--out", "{out}", *QUICK], 0, ""),
    "accommodation-bad": (["accommodation", "--people", "0", "--out", "{out}"], 2, "people"),
    "build-done": (["build", "--out", "{out}", "--no-cad"], 0, ""),
    # refused before any work: a transmission angle the optimiser would refuse (the stack search's
    # refusal, 30 s of searching, is tests/studies/test_build.py's)
    "build-refused": (["build", "--design", "280", "115", "235", "164", "--out", "{out}", "--no-cad"], 2,
                      "transmission angle outside the design limits"),
    "reproduce-done": (["reproduce", "--quick", "--only", "prototype", "--no-pdf", "--no-progress", "--out", "{out}"],
                       0, ""),
    "reproduce-section-refused": (["reproduce", "--quick", "--only", "build", "--no-pdf", "--no-progress", "--config",
                                   "{dir}/crank115.toml", "--out", "{out}"], 1, "section build failed"),
    "reproduce-bad": (["reproduce", "--only", "nosuch", "--out", "{out}"], 2, "--only nosuch"),
}


#: cases whose exit code a faster test already checks in the default run (in this process:
#: tests/studies/test_patients.py's sweep and percentiles, test_classical's command, test_accommodation's,
#: test_robustness's CLI; test_build's subprocess; the percentiles' failing redesign takes the
#: cohort's path, cohort-redesign-fails): slow here, to keep the default suite within its time
SLOW = ("sweep-done", "classical-done", "accommodation-done", "build-done", "robustness-done",
        "percentiles-redesign-fails")


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in SLOW else c for c in CASES])
def test_the_exit_code_of_every_study_command(case, tmp_path):
    argv, code, says = CASES[case]
    (tmp_path / "ok.csv").write_text(PATIENTS_CSV)
    (tmp_path / "stiff.csv").write_text(PATIENTS_CSV + STIFF_PATIENT)
    (tmp_path / "crank115.toml").write_text("[design.lengths]\ncrank_m = 0.115\n")
    (tmp_path / "ipopt_and_de.toml").write_text("paper_readings = false\nband_reference = false\nexchange = false\n")
    argv = [a.format(out=tmp_path / "out", dir=tmp_path) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "studies.cli", *argv], capture_output=True, text=True, timeout=600)
    assert proc.returncode == code, (proc.stdout[-2000:], proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr, proc.stderr
    own = [line for line in proc.stderr.splitlines() if line.startswith(f"ankle-design {argv[0]}: error: ")]
    if code == 2:  # one line, nothing written to stdout, nothing to the output directory
        assert proc.stdout == "" and own == proc.stderr.splitlines() and len(own) == 1, proc.stderr
        assert not (tmp_path / "out").exists()
    elif code == 1 and says:
        assert any(says in line for line in own), proc.stderr
    if code == 0:
        assert own == [], proc.stderr
    assert says in proc.stderr
    if "--json" in argv and code != 2:
        json.loads(proc.stdout)  # the result is still printed, whole
