"""A robustness study on a problem variant: a 70 deg swing in a 80-260 mm box, ground 240 mm.

    python examples/robustness_variant.py [OUT_DIR]   (default: examples_out/robustness_variant)

How often IPOPT (the full-grid NLP and its constraint-exchange twin) reaches a verified
optimum from K = 4 generated starts, for the variant next to the baseline. Writes the study's
records, cases.csv, LaTeX tables, figures and summary.json into OUT_DIR.
"""
import argparse

import ankle_design as ad

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="examples_out/robustness_variant", help="output folder")
out = parser.parse_args().out

variants = (ad.Variant(name="baseline", points=36),
            ad.Variant(name="swing70_box80_260", target_range_deg=70.0, lower_mm=80.0, upper_mm=260.0, ground_mm=240.0,
                       points=36))
config = ad.RobustnessConfig(objectives=("compact", "transmission"), solvers=("ipopt", "ipopt-exchange"),
                             starts=4, variants=variants, jobs=1)
study = ad.robustness(config, out)
for row in study.summary["rows"]:
    print(f"{row['variant']:<18} {row['objective']:<13} {row['solver']:<15} verified {row['verified']}/"
          f"{row['starts']}, best {row['best_fun']:.4g} {row['unit']}")
df = study.to_frame()
print(df.groupby(["variant", "solver"])["success"].mean().to_string())
print(f"wrote {study.out_dir}")
