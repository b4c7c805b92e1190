"""Sweep the rocker's target swing with one built NLP (warm starts) and save a figure.

    python examples/target_sweep.py [OUT_DIR]     (default: examples_out/target_sweep)

Objective ``compact`` (sum of the lengths, mm) on a 48-point crank grid: how long the linkage
must be for a swing of 60..90 deg. Writes sweep.csv and sweep.png into OUT_DIR.
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ankle_design as ad  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="examples_out/target_sweep", help="output folder")
out = Path(parser.parse_args().out)
out.mkdir(parents=True, exist_ok=True)

problem = ad.Problem(objective="compact", points=48)
targets = [60.0, 65.0, 70.0, 75.0, 80.0, 85.0, 90.0]
sweep = ad.sweep(problem, "target_range_deg", targets, warm_start=True)
df = sweep.to_frame()
df.to_csv(out / "sweep.csv", index=False)
print(df[["target_range_deg", "success", "fun", "r1_mm", "r2_mm", "r3_mm", "r4_mm", "nit"]].to_string(index=False))
print(f"{sweep.builds} NLP build(s) for {len(targets)} solves")

fig, ax = plt.subplots(figsize=(4.5, 3.2))
for i, name in enumerate(("ground r1", "crank r2", "coupler r3", "rocker r4")):
    ax.plot(df["target_range_deg"], df[f"r{i + 1}_mm"], marker="o", label=name)
ax.set_xlabel("target rocker swing (deg)")
ax.set_ylabel("optimal length (mm)")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "sweep.png", dpi=120)
print(f"wrote {out / 'sweep.csv'} and {out / 'sweep.png'}")
if not df["success"].all():
    raise SystemExit("a sweep point did not end verified")
