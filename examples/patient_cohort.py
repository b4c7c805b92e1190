"""A patient cohort from a CSV file: the paper's device checked for each patient, and the
device each one needs (IPOPT, objective ``torque``, one built NLP warm-started patient to
patient).

    python examples/patient_cohort.py [OUT_DIR] [--cohort CSV]
        (defaults: examples_out/patient_cohort, examples/cohort.csv next to this script)

Writes patients.csv, patients.tex and patients.json into OUT_DIR.
"""
import argparse
from pathlib import Path

import ankle_design as ad

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="examples_out/patient_cohort", help="output folder")
parser.add_argument("--cohort", default=str(Path(__file__).with_name("cohort.csv")), help="cohort CSV file")
args = parser.parse_args()

cohort = ad.read_cohort(args.cohort)
study = ad.patients(ad.PatientsConfig(patients=cohort, redesign=True, points=48), args.out)
df = study.to_frame()
columns = ["id", "sex", "height_m", "mass_kg", "hand_torque_nm", "torque_margin", "min_factor_of_safety",
           "verdict_overall", "redesign_success", "redesign_r2_mm", "redesign_rocker_range_deg"]
print(df[columns].to_string(index=False))
print(f"wrote {study.out_dir}")
if not df["redesign_success"].all():
    raise SystemExit("a redesign did not end verified")
