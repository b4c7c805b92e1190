"""Every subcommand, every kind of bad input: exit code 2, one line on stderr naming the
option or field, its value and what is valid, nothing on stdout, no file left behind.

The table :data:`CASES` has bad inputs for every name in ``studies.cli.SUBCOMMANDS``; a
command added later without cases fails :func:`test_every_subcommand_has_bad_input_cases`.
Non-finite values (nan, +-inf) are generated for every float option found in the parsers,
so a new float option is covered without editing this file. Most cases run in-process
(``studies.cli.main``) in a temporary working directory whose tree is compared before and
after; a few run the console script in a subprocess, with a timeout as a hang guard.
Unexpected exceptions inside a study: exit 1, one line, the traceback in the record (or,
for the commands without records, in a file the line names).
"""
import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from formulation.design import MAX_LOAD_ARM_M, MAX_LOAD_FORCE_N, DesignError, ExternalLoad, LinkLengths
from formulation.problem import MAX_POINTS, ProblemConfig
from studies import validate
from studies.cli import SUBCOMMANDS, build_parser, main

# TOML files written into the working directory of every case (name -> text)
CONFIGS = {
    "bad_type.toml": 'points = "many"\n',
    "unknown_key.toml": "pionts = 3\n",
    "problem_bad_type.toml": '[problem]\npoints = "many"\n',
    "problem_unknown_key.toml": "[problem]\npointz = 90\n",
    "problem_points_huge.toml": "[problem]\npoints = 100000000\n",
    "problem_nan.toml": "[problem]\ntarget_range_deg = nan\n",
    "starts_huge.toml": "starts = 100000000\n",
    "arm_huge.toml": "[design.load]\narm_m = 1e9\n",
    "force_inf.toml": "[design.load]\nforce_n = inf\n",
    "rocker_1e308.toml": "[design.lengths]\nrocker_m = 1e308\n",
    "triple_rocker.toml": "[design.lengths]\nground_m = 0.3\n",
    "seeds_negative.toml": "seeds = [-1]\n",
    "seeds_float.toml": "seeds = [0, 1e308]\n",
    "seeds_huge.toml": f"seeds = [0, {2**32}]\n",
    "seeds_many.toml": f"seeds = {list(range(validate.MAX_SEEDS + 1))}\n",
    "compare_points_huge.toml": "points = 100000000\n",
    "comparison_points_huge.toml": "comparison_points = 100000000\n",
    "dpi_huge.toml": "dpi = 100000\n",
    "out_under_file.toml": 'out_dir = "afile/x"\n',
    "not_utf8.toml": b"points = \xff\xfe\n",
    "robust_bad_type.toml": 'starts = "many"\n',
    "patients_bad_type.toml": 'height_m = "tall"\n',
    "patients_two_modes.toml": "percentiles = true\n",
    "robust_variant_1e308.toml": "[[variants]]\ntarget_range_deg = 1e308\n",
    "robust_variant_unknown.toml": "[[variants]]\npionts = 36\n",
    "classical_q_low.toml": "time_ratios = [1.0, 0.5]\n",
    "time_ratio_reversed.toml": "[problem]\ntime_ratio_bounds = [1.2, 1.1]\n",
    "time_ratio_nan.toml": "[problem]\ntime_ratio_bounds = [1.0, nan]\n",
}

# (argv after the command, words the stderr line must contain, category). Relative paths
# are in the case's working directory: ``afile`` is a regular file, ``adir`` a directory.
CASES = {
    "analyze": [
        (["--lengths", "280", "104", "235"], ["--lengths", "expected 4 lengths", "got 3"], "missing value"),
        (["--lengths"], ["--lengths", "expected at least one argument"], "missing value"),
        (["--points"], ["--points", "expected one argument"], "missing value"),
        (["--lengths", "280", "104", "235", "164", "5"], ["--lengths", "expected 4 lengths", "got 5"],
         "extra value"),
        (["--points", "36", "72"], ["unrecognized arguments: 72"], "extra value"),
        (["--pionts", "36"], ["unrecognized arguments: --pionts"], "unknown option"),
        (["--lengths", "280", "104", "235", "1e308"], ["--lengths", "rocker_mm = 1e+308", "<= 2000 mm"],
         "1e308"),
        (["--lengths", "280", "nan", "235", "164"], ["--lengths", "'nan'", "finite"], "nan"),
        (["--lengths", "280", "inf", "235", "164"], ["--lengths", "'inf'", "finite"], "inf"),
        (["--lengths", "280", "0", "235", "164"], ["--lengths", "crank_mm = 0.0", "> 0"], "zero length"),
        (["--lengths", "280", "-104", "235", "164"], ["--lengths", "crank_mm = -104.0", "> 0"],
         "negative length"),
        (["--lengths", "300", "130", "235", "164"], ["--lengths", "not a crank-rocker", "430 mm"],
         "not a crank-rocker"),
        (["--lengths", "250", "100", "200", "150"], ["--lengths", "change-point"], "not a crank-rocker"),
        (["--lengths", "100", "200", "250", "220"], ["--lengths", "double-crank"], "not a crank-rocker"),
        (["--points", "100000000"], ["--points = 100000000", f"4..{validate.MAX_ANALYZE_POINTS}"],
         "absurd count"),
        (["--points", "3"], ["--points = 3", "4.."], "absurd count"),
        (["--points", "-5"], ["--points = -5", "4.."], "absurd count"),
        (["--points", "1e3"], ["--points", "'1e3'"], "wrong type"),
        (["--points", "abc"], ["--points", "'abc'"], "wrong type"),
        (["--load=abc"], ["--load", "'abc'", "expected a number"], "wrong type"),
        (["--load=1e308"], ["--load = 1e+308 N", "(0, 10000] N"], "1e308"),
        (["--load=0"], ["--load = 0.0 N", "(0, 10000] N"], "load range"),
        (["--load=-5"], ["--load = -5.0 N", "(0, 10000] N"], "load range"),
        (["--load=20000"], ["--load = 20000.0 N", "(0, 10000] N"], "load range"),
        (["--load-arm=1e9"], ["--load-arm = 1000000000.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--load-arm=1e308"], ["--load-arm = 1e+308 mm", "(0, 1000] mm"], "1e308"),
        (["--load-arm=0"], ["--load-arm = 0.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--load-arm=-82"], ["--load-arm = -82.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--load-direction=1e308"], ["--load-direction", "direction_deg = 1e+308", "[-360, 360]"], "1e308"),
    ],
    "optimize": [
        (["--bounds-mm", "100"], ["--bounds-mm", "expected 2 arguments"], "missing value"),
        (["--starts"], ["--starts", "expected one argument"], "missing value"),
        (["--config"], ["--config", "expected one argument"], "missing value"),
        (["--seed", "1", "2"], ["unrecognized arguments: 2"], "extra value"),
        (["--bounds-mm", "100", "300", "400"], ["unrecognized arguments: 400"], "extra value"),
        (["--starts", "100000000"], ["--starts = 100000000", f"1..{validate.MAX_STARTS}"], "absurd count"),
        (["--starts", "0"], ["--starts = 0", "1.."], "absurd count"),
        (["--points", "100000000"], ["--points = 100000000", "8..3600"], "absurd count"),
        (["--points", "7"], ["--points = 7", "8..3600"], "absurd count"),
        (["--seed", "-1"], ["--seed = -1", f"0..{validate.MAX_SEED}"], "absurd count"),
        (["--seed", str(2**32)], [f"--seed = {2**32}", f"0..{validate.MAX_SEED}"], "absurd count"),
        (["--objective", "nope"], ["--objective", "'nope'", "transmission"], "wrong type"),
        (["--solver", "ipopt", "--paper-reading", "printed"], ["paper_reading = 'printed'", "only with"],
         "inconsistent"),
        (["--bounds-mm", "100", "1e308"], ["upper_mm = 1e+308", "(0, 2000.0]"], "1e308"),
        (["--bounds-mm", "0", "300"], ["lower_mm = 0.0", "(0, 2000.0]"], "zero length"),
        (["--bounds-mm", "-5", "300"], ["lower_mm = -5.0", "(0, 2000.0]"], "negative length"),
        (["--bounds-mm", "300", "100"], ["upper_mm = 100.0", "> lower_mm = 300.0"], "inconsistent"),
        (["--ground-mm=1e308"], ["ground_mm = 1e+308", "[100.0, 300.0]"], "1e308"),
        (["--target-range-deg=1e308"], ["target_range_deg = 1e+308", "(0, 180]"], "1e308"),
        (["--transmission-deg", "30", "1e308"], ["transmission_max_deg = 1e+308", "[90, 180]"], "1e308"),
        (["--load=1e308"], ["--load = 1e+308 N", "(0, 10000] N"], "load range"),
        (["--load-arm=1e9"], ["--load-arm = 1000000000.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--load-arm=0"], ["--load-arm = 0.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--config", "problem_bad_type.toml"], ["problem.points", "'many'", "whole number"], "config type"),
        (["--config", "problem_unknown_key.toml"], ["problem.pointz", "unknown key", "points"],
         "config unknown key"),
        (["--config", "problem_points_huge.toml"], ["problem.points", "100000000", "8..3600"], "config count"),
        (["--config", "problem_nan.toml"], ["problem.target_range_deg", "nan"], "config nan"),
        (["--config", "starts_huge.toml"], ["starts", "100000000", "1..100"], "config count"),
        (["--config", "arm_huge.toml"], ["design.load.arm_m", "1000000000.0", "<= 1 m"], "config range"),
        (["--config", "force_inf.toml"], ["design.load.force_n", "inf", "finite"], "config range"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "missing.toml"], ["'missing.toml'", "not found"], "config missing"),
        (["--config", "not_utf8.toml"], ["'not_utf8.toml'", "expected a TOML file"], "config unreadable"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
        (["--time-ratio", "0.9"], ["--time-ratio = 0.9", "[1, 5]", ">= 1 by definition"], "time ratio range"),
        (["--time-ratio", "1e308"], ["--time-ratio = 1e+308", "[1, 5]"], "1e308"),
        (["--time-ratio-bounds", "1.2", "1.1"], ["--time-ratio-bounds = 1.2 1.1", "LO <= HI"], "inconsistent"),
        (["--time-ratio-bounds", "0.5", "1.1"], ["--time-ratio-bounds = 0.5 1.1", "[1, 5]"], "time ratio range"),
        (["--time-ratio-bounds", "1.1"], ["--time-ratio-bounds", "expected 2 arguments"], "missing value"),
        (["--time-ratio", "1.1", "--time-ratio-bounds", "1", "2"], ["--time-ratio = 1.1", "give one"],
         "inconsistent"),
        (["--slow-stroke", "with-crank"], ["--slow-stroke = with-crank", "only with --time-ratio"], "inconsistent"),
        (["--slow-stroke", "sideways"], ["--slow-stroke", "'sideways'", "with-crank"], "wrong type"),
        (["--config", "time_ratio_reversed.toml"], ["problem.time_ratio_bounds", "LO must be <= HI"],
         "inconsistent"),
        (["--config", "time_ratio_nan.toml"], ["problem.time_ratio_bounds", "nan", "finite"], "nan"),
    ],
    "classical": [
        (["--swings-deg"], ["--swings-deg", "expected at least one argument"], "missing value"),
        (["--bounds-mm", "5"], ["--bounds-mm", "expected 2 arguments"], "missing value"),
        (["--points", "72", "90"], ["unrecognized arguments: 90"], "extra value"),
        (["--points", "100000000"], ["--points = 100000000", "8..3600"], "absurd count"),
        (["--starts", "0"], ["--starts = 0", "1..100"], "absurd count"),
        (["--jobs", "1000"], ["--jobs = 1000", "1..256"], "absurd count"),
        (["--swings-deg", *map(str, range(1, 62))], ["--swings-deg", "61 values", "at most 60"], "absurd count"),
        (["--swings-deg", "0"], ["--swings-deg = 0", "(0, 180)"], "swing range"),
        (["--swings-deg", "180"], ["--swings-deg = 180", "(0, 180)"], "swing range"),
        (["--swings-deg", "1e308"], ["--swings-deg = 1e+308", "(0, 180)"], "1e308"),
        (["--swings-deg", "40", "40"], ["--swings-deg = 40 40", "values repeat"], "inconsistent"),
        (["--time-ratios", "0.9"], ["--time-ratios = 0.9", "[1, 5]", ">= 1 by definition"], "time ratio range"),
        (["--time-ratios", "1.2", "1.2"], ["--time-ratios = 1.2 1.2", "values repeat"], "inconsistent"),
        (["--bounds-mm", "300", "100"], ["upper_mm = 100.0", "> lower_mm = 300.0"], "inconsistent"),
        (["--ground-mm", "3000"], ["ground_mm = 3000.0", "[5.0, 1000.0]"], "length range"),
        (["--solver", "de"], ["--solver", "'de'", "ipopt"], "wrong type"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/sub/dir"], ["--out = 'afile/sub/dir'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--config", "bad_type.toml"], ["points", "'many'", "whole number"], "config type"),
        (["--config", "unknown_key.toml"], ["pionts", "unknown key", "swings_deg"], "config unknown key"),
        (["--config", "classical_q_low.toml"], ["time_ratios", "0.5", "[1, 5]"], "config range"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
        (["--time-ratios", "0.9", "--out", "fresh"], ["--time-ratios = 0.9"], "time ratio range"),
    ],
    "compare": [
        (["--seeds"], ["--seeds", "expected one argument"], "missing value"),
        (["--out"], ["--out", "expected one argument"], "missing value"),
        (["--seeds", "2", "3"], ["unrecognized arguments: 3"], "extra value"),
        (["--seeds", "100000000"], ["--seeds = 100000000", f"1..{validate.MAX_SEEDS}"], "absurd count"),
        (["--seeds", "0"], ["--seeds = 0", "1.."], "absurd count"),
        (["--seeds", "-3"], ["--seeds = -3", "1.."], "absurd count"),
        (["--seeds", "abc"], ["--seeds", "'abc'"], "wrong type"),
        (["--starts", "100000000"], ["--starts = 100000000", "1..100"], "absurd count"),
        (["--points", "100000000"], ["--points = 100000000", "8..3600"], "absurd count"),
        (["--de-maxiter", "0"], ["--de-maxiter = 0", "1..100000"], "absurd count"),
        (["--jobs", "1000"], ["--jobs = 1000", "1..256"], "absurd count"),
        (["--jobs", "1", "--scheduler", "tcp://127.0.0.1:9"], ["not allowed with argument"], "inconsistent"),
        (["--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"],
         ["--scheduler = 'tcp://127.0.0.1:9'", "cannot reach"], "scheduler unreachable"),
        (["--de-tol=2"], ["--de-tol = 2.0", "[0, 1]"], "absurd count"),
        (["--de-tol=1e308"], ["--de-tol = 1e+308", "[0, 1]"], "1e308"),
        (["--ground-mm", "nan"], ["--ground-mm = 'nan'", "finite length"], "nan"),
        (["--ground-mm", "inf"], ["--ground-mm = 'inf'", "finite length"], "inf"),
        (["--ground-mm", "1e308"], ["ground_mm = 1e+308", "[100.0, 300.0]"], "1e308"),
        (["--ground-mm", "0"], ["ground_mm = 0.0", "[100.0, 300.0]"], "zero length"),
        (["--ground-mm", "-280"], ["ground_mm = -280.0", "[100.0, 300.0]"], "negative length"),
        (["--ground-mm", "abc"], ["--ground-mm = 'abc'", "'free'"], "wrong type"),
        (["--objectives", "nope"], ["--objectives", "'nope'"], "wrong type"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/sub/dir"], ["--out = 'afile/sub/dir'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--out", "/proc/x/y/z"], ["--out = '/proc/x/y/z'", "cannot create"], "out uncreatable"),
        (["--config", "bad_type.toml"], ["points", "'many'", "whole number"], "config type"),
        (["--config", "unknown_key.toml"], ["pionts", "unknown key", "seeds"], "config unknown key"),
        (["--config", "seeds_negative.toml"], ["seeds", "-1"], "config count"),
        (["--config", "seeds_float.toml"], ["seeds[1]", "1e+308", "whole number"], "config type"),
        (["--config", "seeds_huge.toml"], ["seeds", str(2**32), f"0..{validate.MAX_SEED}"], "config count"),
        (["--config", "seeds_many.toml"], ["seeds", f"1..{validate.MAX_SEEDS}"], "config count"),
        (["--config", "compare_points_huge.toml"], ["points", "100000000", "8..3600"], "config count"),
        (["--config", "force_inf.toml"], ["design.load.force_n", "inf"], "config range"),
        (["--config", "arm_huge.toml"], ["design.load.arm_m", "<= 1 m"], "config range"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
        # the output directory is checked last, but a bad option still wins over a good --out
        (["--seeds", "0", "--out", "fresh"], ["--seeds = 0"], "absurd count"),
    ],
    "robustness": [
        (["--starts"], ["--starts", "expected one argument"], "missing value"),
        (["--target-range-deg"], ["--target-range-deg", "expected at least one argument"], "missing value"),
        (["--seed", "1", "2"], ["unrecognized arguments: 2"], "extra value"),
        (["--starts", "100000000"], ["starts = 100000000", "1..100000"], "absurd count"),
        (["--starts", "0"], ["starts = 0", "1..100000"], "absurd count"),
        (["--de-starts", "-1"], ["--de-starts = -1", "1..100000"], "absurd count"),
        (["--points", "100000000"], ["points = 100000000", "8..3600"], "absurd count"),
        (["--jobs", "0"], ["--jobs = 0", "1..256"], "absurd count"),
        (["--jobs", "100000"], ["--jobs = 100000", "1..256"], "absurd count"),
        (["--seed", "-1"], ["seed = -1", "0..4294967295"], "absurd count"),
        (["--target-range-deg", "1e308"], ["target_range_deg = 1e+308", "(0, 180]"], "1e308"),
        (["--target-range-deg", "0"], ["target_range_deg = 0.0", "(0, 180]"], "zero length"),
        (["--target-range-deg", "80", "80"], ["names repeat"], "inconsistent"),
        (["--solvers", "simplex"], ["--solvers", "'simplex'"], "wrong type"),
        (["--generators", "grid"], ["--generators", "'grid'"], "wrong type"),
        (["--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"], ["not allowed with argument"], "inconsistent"),
        (["--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"],
         ["--scheduler = 'tcp://127.0.0.1:9'", "cannot reach", "within 1 s"], "scheduler unreachable"),
        (["--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "0"],
         ["--scheduler-timeout = 0.0 s", "(0, 3600] s"], "absurd count"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/x"], ["--out = 'afile/x'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--config", "bad_type.toml"], ["points", "unknown key"], "config unknown key"),
        (["--config", "robust_bad_type.toml"], ["starts", "'many'", "whole number"], "config type"),
        (["--config", "robust_variant_1e308.toml"], ["variants[0]", "target_range_deg = 1e+308"], "1e308"),
        (["--config", "robust_variant_unknown.toml"], ["variants[0].pionts", "unknown key"], "config unknown key"),
        (["--config", "arm_huge.toml"], ["design.load.arm_m", "<= 1 m"], "config range"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
    ],
    "reproduce": [
        (["--points"], ["--points", "expected one argument"], "missing value"),
        (["--only"], ["--only", "expected at least one argument"], "missing value"),
        (["--quick", "extra"], ["unrecognized arguments: extra"], "extra value"),
        (["--points", "100000000"], ["--points = 100000000", "4..3600"], "absurd count"),
        (["--points", "3"], ["--points = 3", "4..3600"], "absurd count"),
        (["--quick", "--points", "100000000"], ["--points = 100000000"], "absurd count"),
        (["--points", "nan"], ["--points", "'nan'"], "nan"),
        (["--only", "nope"], ["--only nope", "no such section", "kinematics"], "unknown section"),
        (["--out", "/proc/forbidden"], ["--out = '/proc/forbidden'", "cannot create"], "out uncreatable"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/x"], ["--out = 'afile/x'", "parent 'afile'"], "out under file"),
        (["--config", "out_under_file.toml"], ["out_dir = 'afile/x'", "parent 'afile'"], "out under file"),
        (["--config", "bad_type.toml"], ["points", "'many'", "whole number"], "config type"),
        (["--config", "unknown_key.toml"], ["pionts", "unknown key", "points"], "config unknown key"),
        (["--config", "rocker_1e308.toml"], ["design.lengths.rocker_m", "1e+308", "<= 2 m"], "1e308"),
        (["--config", "triple_rocker.toml"], ["design.lengths", "not a crank-rocker"], "not a crank-rocker"),
        (["--config", "arm_huge.toml"], ["design.load.arm_m", "1000000000.0", "<= 1 m"], "config range"),
        (["--config", "force_inf.toml"], ["design.load.force_n", "inf"], "inf"),
        (["--config", "seeds_negative.toml"], ["seeds", "-1", "0.."], "config count"),
        (["--config", "seeds_huge.toml"], ["seeds", str(2**32), f"0..{validate.MAX_SEED}"], "config count"),
        (["--config", "comparison_points_huge.toml"], ["comparison_points", "100000000", "36000"],
         "config count"),
        (["--config", "dpi_huge.toml"], ["dpi", "100000", "600"], "config count"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "missing.toml"], ["'missing.toml'", "not found"], "config missing"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
    ],
    "tolerance": [
        (["--samples"], ["--samples", "expected one argument"], "missing value"),
        (["--lengths", "280", "104", "235"], ["--lengths", "expected 4 lengths", "got 3"], "missing value"),
        (["--seed", "1", "2"], ["unrecognized arguments: 2"], "extra value"),
        (["--tolerance-mm", "1", "2"], ["--tolerance-mm", "expected 1 value", "or 4", "got 2"], "extra value"),
        (["--samples", str(10**9)], [f"--samples = {10**9}", "1..200000"], "absurd count"),
        (["--samples", "0"], ["--samples = 0", "1..200000"], "absurd count"),
        (["--seed", "-1"], ["--seed = -1", f"0..{validate.MAX_SEED}"], "absurd count"),
        (["--tolerance-mm", "1e308"], ["--tolerance-mm = 1e+308 mm", "(0, 20] mm"], "1e308"),
        (["--tolerance-mm", "0"], ["--tolerance-mm = 0.0 mm", "(0, 20] mm"], "tolerance range"),
        (["--tolerance-mm=-1"], ["--tolerance-mm = -1.0 mm", "(0, 20] mm"], "tolerance range"),
        (["--clearance-mm=1e308"], ["--clearance-mm = 1e+308 mm", "[0, 5] mm"], "1e308"),
        (["--allowed-deg=0"], ["--allowed-deg = 0.0 deg", "(0, 90] deg"], "absurd count"),
        (["--distribution", "gauss"], ["--distribution", "'gauss'", "uniform"], "wrong type"),
        (["--lengths", "300", "130", "235", "164"], ["--lengths", "not a crank-rocker"], "not a crank-rocker"),
        (["--load=1e308"], ["--load = 1e+308 N", "(0, 10000] N"], "load range"),
        (["--load-arm=0"], ["--load-arm = 0.0 mm", "(0, 1000] mm"], "load arm range"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/sub"], ["--out = 'afile/sub'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--samples", "0", "--out", "fresh"], ["--samples = 0"], "absurd count"),
    ],
    "accommodation": [  # more in tests/studies/test_accommodation.py
        (["--people", "--out", "o"], ["--people", "expected one argument"], "missing value"),
        (["--design", "280", "104", "--out", "o"], ["--design", "expected 4 arguments"], "missing value"),
        (["--people", "10", "20", "--out", "o"], ["unrecognized arguments: 20"], "extra value"),
        (["--people", "100000000", "--out", "o"], ["--people = 100000000", "1..10000000"], "absurd count"),
        (["--optimize-settings", "50", "--out", "o"], ["--optimize-settings = 50", "1..5"], "absurd count"),
        (["--settings-deg", *map(str, range(30, 37)), "--out", "o"], ["--settings-deg", "7 values", "1..6"],
         "absurd count"),
        (["--use-fraction", "1e308", "--out", "o"], ["--use-fraction = 1e+308", "[0, 1]"], "1e308"),
        (["--settings-deg", "1e308", "--out", "o"], ["--settings-deg", "swing 1e+308 deg"], "1e308"),
        (["--settings-deg", "88", "--out", "o"], ["--settings-deg", "swing 88 deg", "0.01 deg check"],
         "inconsistent"),
        (["--paretic", "early", "--strength-fraction", "0.5", "--out", "o"], ["not allowed with argument"],
         "inconsistent"),
        (["--sex", "other", "--out", "o"], ["--sex", "invalid choice"], "wrong type"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/sub/dir"], ["--out = 'afile/sub/dir'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
    ],
    "patients": [  # more (cohort CSV rows, every Patient field) in tests/studies/test_patients.py
        (["--config", "patients_bad_type.toml"], ["height_m = 'tall'", "expected a number"], "config type"),
        (["--config", "unknown_key.toml"], ["pionts: unknown key", "height_m"], "config unknown key"),
        (["--config", "patients_two_modes.toml", "--sweep"], ["--percentiles and --sweep", "one of them"],
         "inconsistent"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
        (["--height-m"], ["--height-m", "expected one argument"], "missing value"),
        (["--design", "280", "104", "235"], ["--design", "expected 4 arguments"], "missing value"),
        (["--height-m", "1.6", "--mass-kg", "60"], ["--sex: missing", "--height-m H --mass-kg M"], "missing value"),
        (["--percentiles"], ["--out: missing"], "missing value"),
        (["--height-m", "1.6", "1.7"], ["unrecognized arguments: 1.7"], "extra value"),
        (["--design", "280", "104", "235", "164", "5"], ["unrecognized arguments: 5"], "extra value"),
        (["--points", "100000000"], ["--points = 100000000", "8..3600"], "absurd count"),
        (["--grid", "100000000"], ["--grid = 100000000", "2..60"], "absurd count"),
        (["--height-m=1e308", "--mass-kg", "60", "--sex", "female"], ["--height-m", "height_m = 1e+308", "[0.5, 2.6] m"],
         "1e308"),
        (["--height-m", "1.6", "--mass-kg=1e308", "--sex", "male"], ["--mass-kg", "mass_kg = 1e+308", "[10, 400] kg"],
         "1e308"),
        (["--height-m", "160", "--mass-kg", "60", "--sex", "male"], ["--height-m", "height_m = 160.0", "[0.5, 2.6] m"],
         "bad patient"),
        (["--height-m", "1.6", "--mass-kg", "60", "--sex", "other"], ["--sex", "'other'", "female"], "bad patient"),
        (["--design", "300", "130", "235", "164", "--height-m", "1.6", "--mass-kg", "60", "--sex", "male"],
         ["--design", "not a crank-rocker"], "not a crank-rocker"),
        (["--sweep", "--heights-m", "1.9", "1.5", "--out", "fresh"], ["--heights-m = 1.9 1.5 m", "LO < HI"],
         "inconsistent"),
        (["--percentiles", "--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--percentiles", "--out", "afile/x"], ["--out = 'afile/x'", "parent 'afile'"], "out under file"),
        (["--sweep", "--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--cohort", "missing.csv", "--out", "fresh"], ["--cohort = 'missing.csv'", "not found"], "cohort missing"),
        (["--percentiles", "--settings-deg", "40", "200", "--out", "fresh"], ["--settings-deg = 200.0 deg", "(0, 180)"],
         "settings range"),
        (["--height-m", "1.7", "--mass-kg", "70", "--sex", "male", "--redesign", "--time-ratio-bounds", "0.9", "1.05"],
         ["--time-ratio-bounds = 0.9 1.05", "[1, 5]", ">= 1 by definition"], "time ratio range"),
        (["--height-m", "1.7", "--mass-kg", "70", "--sex", "male", "--redesign", "--time-ratio-bounds", "1.1", "1"],
         ["--time-ratio-bounds = 1.1 1", "LO <= HI"], "inconsistent"),
        (["--height-m", "1.7", "--mass-kg", "70", "--sex", "male", "--time-ratio-bounds", "1", "1.05"],
         ["--time-ratio-bounds", "only with --redesign"], "inconsistent"),
    ],
    "build": [  # more (a non-crank-rocker, an overstressed section, a collision) in tests/studies/test_build.py
        (["--design", "280", "104"], ["--design", "expected 4 arguments"], "missing value"),
        (["--design", "280", "104", "235", "164", "9", "--out", "fresh"], ["unrecognized arguments: 9"],
         "extra value"),
        (["--points", "7", "--out", "fresh"], ["--points = 7", "360..7200"], "absurd count"),
        (["--design", "280", "104", "235", "1e308", "--out", "fresh"], ["--design", "rocker_mm = 1e+308",
                                                                       "(0, 2000] mm"], "1e308"),
        (["--load=1e308", "--out", "fresh"], ["--load = 1e+308", "(0, 10000] N"], "load range"),
        (["--load-arm=0", "--out", "fresh"], ["--load-arm = 0.0", "(0, 1000] mm"], "load arm range"),
        (["--layers", "0", "0", "1", "2", "--out", "fresh"], ["--layers", "O2", "different planes"], "inconsistent"),
        (["--design", "280", "104", "235", "50", "--out", "fresh"], ["--design = 280 104 235 50",
                                                                    "not a crank-rocker"], "not a crank-rocker"),
        # the device is built before --out is looked at: at the least clearance grid, 360
        (["--points", "360", "--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--points", "360", "--out", "afile/sub/dir"], ["--out = 'afile/sub/dir'", "parent 'afile'"],
         "out under file"),
        (["--points", "360", "--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
    ],
    "serve": [  # more (a short token, a port in use, a token beyond loopback) in tests/web/test_web_serve.py
        (["--port"], ["--port", "expected one argument"], "missing value"),
        (["--port", "8765", "9"], ["unrecognized arguments: 9"], "extra value"),
        (["--port", "70000"], ["--port = 70000", "0..65535"], "absurd count"),
        (["--workers", "100000"], ["--workers = 100000", "1..64"], "absurd count"),
        (["--threads", "0"], ["--threads = 0", "1..256"], "absurd count"),
        (["--time-limit-s=1e308"], ["--time-limit-s = 1e+308 s", "(0, 600] s"], "1e308"),
        (["--host", "0.0.0.0"], ["--host 0.0.0.0", "not a loopback address", "ANKLE_DESIGN_TOKEN"], "no token"),
    ],
    "tradeoff": [  # more (the front's own edges) in tests/studies/test_tradeoff.py
        (["--objectives", "compact"], ["--objectives", "expected 2 arguments"], "missing value"),
        (["--points", "5", "7"], ["unrecognized arguments: 7"], "extra value"),
        (["--points", "100000000"], ["--points = 100000000", "2..200"], "absurd count"),
        (["--points", "1"], ["--points = 1", "2..200"], "absurd count"),
        (["--chains", "0"], ["--chains = 0", "1..64"], "absurd count"),
        (["--grid-points", "7"], ["--grid-points = 7", "8..3600"], "absurd count"),
        (["--objectives", "compact", "compact"], ["--objectives = compact compact", "two different"], "inconsistent"),
        (["--objectives", "compact", "nope"], ["--objectives", "'nope'", "smoothness"], "wrong type"),
        (["--ground-mm", "1e308"], ["ground_mm = 1e+308", "[100.0, 300.0]"], "1e308"),
        (["--ground-mm", "wide"], ["--ground-mm = 'wide'", "'free'"], "wrong type"),
        (["--reference-mm", "280", "104", "235"], ["--reference-mm = 280 104 235", "four finite lengths"],
         "missing value"),
        (["--reference-mm", "280", "104", "235", "1e308"], ["--reference-mm = 280 104 235 1e308", "rocker_m", "<= 2 m"], "1e308"),
        (["--target-range-deg=1e308"], ["target_range_deg = 1e+308", "(0, 180]"], "1e308"),
        (["--out", "afile"], ["--out = 'afile'", "not a directory"], "out file"),
        (["--out", "afile/sub/dir"], ["--out = 'afile/sub/dir'", "parent 'afile'"], "out under file"),
        (["--out", "/proc/x"], ["--out = '/proc/x'", "cannot create"], "out uncreatable"),
        (["--config", "bad_type.toml"], ["points", "'many'", "whole number"], "config type"),
        (["--config", "unknown_key.toml"], ["pionts", "unknown key", "objectives"], "config unknown key"),
        (["--config", "adir"], ["'adir'", "is a directory"], "config directory"),
        (["--config", "/proc/self/mem"], ["'/proc/self/mem'", "cannot be read"], "config unreadable"),
    ],
}


def _sub_parsers() -> dict:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _options(command: str) -> dict:
    return {s: a for a in _sub_parsers()[command]._actions for s in a.option_strings}


def _float_options():
    """(command, option, nargs) for every float-valued option of every subcommand."""
    out = []
    for command, p in _sub_parsers().items():
        for a in p._actions:
            if a.option_strings and a.type is validate.finite_float:
                n = a.nargs if isinstance(a.nargs, int) else 1
                out.append((command, a.option_strings[-1], n))
    return out


def _run(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's own errors
        return exc.code


def _tree(root: Path) -> list[str]:
    return sorted(p.relative_to(root).as_posix() + ("/" if p.is_dir() else "") for p in root.rglob("*"))


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A working directory with a regular file, a directory and the TOML files of CONFIGS."""
    (tmp_path / "afile").write_text("a regular file\n")
    (tmp_path / "adir").mkdir()
    for name, text in CONFIGS.items():
        (tmp_path / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _check_refused(command, argv, words, workdir, capsys, assert_cli_error):
    before = _tree(workdir)
    code = _run([command, *argv])
    out, err = capsys.readouterr()
    assert_cli_error(code, out, err, command)
    for w in words:
        assert w in err, f"{w!r} not in {err!r}"
    assert _tree(workdir) == before  # nothing written, no --out created
    for a in argv:
        if a.startswith("/proc/x") or a == "/proc/forbidden":
            assert not Path(a).exists()


CASE_PARAMS = [pytest.param(command, argv, words, id=f"{command}:{category}:{' '.join(argv)}")
               for command, cases in CASES.items() for argv, words, category in cases]


@pytest.mark.parametrize("command, argv, words", CASE_PARAMS)
def test_bad_input_is_refused_in_one_line(command, argv, words, workdir, capsys, assert_cli_error):
    _check_refused(command, argv, words, workdir, capsys, assert_cli_error)


# "--opt=-inf" for a one-value option: argparse would read a bare "-inf" as an option name.
# An option of two values cannot take "-inf" at all (argparse: "expected 2 arguments",
# naming the option), so those pairs are not generated.
NON_FINITE = [pytest.param(c, o, n, v, id=f"{c}:{o}:{v}") for c, o, n in _float_options()
              for v in ("nan", "inf", "-inf", "NaN", "-Infinity") if n == 1 or not v.startswith("-")]


@pytest.mark.parametrize("command, option, nargs, value", NON_FINITE)
def test_every_float_option_refuses_non_finite_values(command, option, nargs, value, workdir, capsys,
                                                      assert_cli_error):
    argv = [f"{option}={value}"] if nargs == 1 else [option, *([value] * nargs)]
    _check_refused(command, argv, [f"argument {option}", repr(value), "finite"], workdir, capsys,
                   assert_cli_error)


def test_no_option_uses_plain_float():
    """argparse's float accepts 'nan' and 'inf': every float option must use finite_float."""
    plain = [(c, a.option_strings) for c, p in _sub_parsers().items() for a in p._actions if a.type is float]
    assert plain == []
    assert len(_float_options()) >= 10  # the generated cases above do run


REQUIRED = {"missing value", "extra value", "absurd count", "1e308"}


def test_every_subcommand_has_bad_input_cases():
    assert set(SUBCOMMANDS) == set(CASES), "every subcommand needs a row in CASES"
    for command in SUBCOMMANDS:
        categories = {c for _, _, c in CASES[command]}
        options = _options(command)
        need = set(REQUIRED)
        if "--config" in options:
            need |= {"config type", "config unknown key", "config directory", "config unreadable"}
        if "--out" in options:
            need |= {"out file", "out under file", "out uncreatable"}
        if "--load" in options or "--load-arm" in options:
            need |= {"load range", "load arm range"}
        assert need <= categories, f"{command}: no bad-input cases for {sorted(need - categories)}"


def test_unreadable_config_is_one_line(workdir, capsys, assert_cli_error, monkeypatch):
    """Permission denied (chmod does not hold for root, so the error is injected)."""
    real_open = Path.open

    def deny(self, *args, **kwargs):
        if self.name == "bad_type.toml":
            raise PermissionError(13, "Permission denied", str(self))
        return real_open(self, *args, **kwargs)

    monkeypatch.setattr(Path, "open", deny)
    for command in ("optimize", "compare", "reproduce"):
        _check_refused(command, ["--config", "bad_type.toml"], ["'bad_type.toml'", "Permission denied"],
                       workdir, capsys, assert_cli_error)


def test_a_failed_out_creation_leaves_nothing(tmp_path, monkeypatch):
    """prepare_out_dir makes the missing parents one by one; when a later one fails the
    earlier ones are removed again."""
    real_mkdir = Path.mkdir

    def fail_at_leaf(self, *args, **kwargs):
        if self.name == "c":
            raise OSError(28, "No space left on device")
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", fail_at_leaf)
    with pytest.raises(validate.UsageError, match=r"--out = '.*a/b/c': cannot create .*No space left"):
        validate.prepare_out_dir(tmp_path / "a" / "b" / "c")
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(Path, "mkdir", real_mkdir)
    assert validate.prepare_out_dir(tmp_path / "a" / "b" / "c").is_dir()
    assert validate.prepare_out_dir(tmp_path / "a").is_dir()  # an existing directory is fine


# --- a few through the real console script: a hang guard -----------------------------------------

SUBPROCESS_CASES = [  # the inputs a user found by hand
    (["reproduce", "--out", "/proc/forbidden"], "--out = '/proc/forbidden'"),
    (["optimize", "--starts", "100000000"], "--starts = 100000000"),
    (["analyze", "--points", "100000000"], "--points = 100000000"),
    (["analyze", "--lengths", "280", "104", "235", "1e308"], "rocker_mm = 1e+308"),
    (["analyze", "--load-arm", "1e9"], "--load-arm = 1000000000.0 mm"),
]


@pytest.mark.parametrize("argv, words", SUBPROCESS_CASES, ids=[" ".join(a) for a, _ in SUBPROCESS_CASES])
def test_console_script_refuses_in_one_line(argv, words, tmp_path, assert_cli_error):
    # the script of the interpreter running the tests (its venv), not another one on PATH
    exe = Path(sys.executable).with_name("ankle-design")
    exe = str(exe) if exe.exists() else shutil.which("ankle-design")
    assert exe, "the ankle-design console script is not installed (pip install -e .)"
    proc = subprocess.run([exe, *argv], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert_cli_error(proc.returncode, proc.stdout, proc.stderr, argv[0])
    assert words in proc.stderr
    assert list(tmp_path.iterdir()) == []


# --- unexpected exceptions: exit 1, one line, the traceback kept ---------------------------------

def _boom(*args, **kwargs):
    raise RuntimeError("deliberate failure\nover two lines")


def _value_boom(*args, **kwargs):
    raise ValueError("deliberate failure\nover two lines")


def _check_internal_error(code, out, err, command):
    assert code == 1
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith(f"ankle-design {command}: ")
    assert "deliberate failure over two lines" in err


@pytest.mark.parametrize("command, target, argv", [
    ("analyze", "studies.analyze.analyze", ["--points", "36"]),
    ("optimize", "solvers.multistart.best_of_starts", ["--points", "36", "--starts", "1"]),
])
def test_unexpected_exception_without_records_names_a_traceback_file(command, target, argv, tmp_path,
                                                                     monkeypatch, capsys):
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(f"{module}.{name}", _boom)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    code = main([command, *argv])
    out, err = capsys.readouterr()
    _check_internal_error(code, out, err, command)
    assert out == ""
    assert "internal error: RuntimeError" in err
    files = list(tmp_path.glob(f"ankle-design-{command}-*.traceback.txt"))
    assert len(files) == 1 and str(files[0]) in err
    text = files[0].read_text()
    assert text.startswith("Traceback") and "deliberate failure" in text and f"{name}" in text


def test_unexpected_exception_in_a_compare_case_is_in_its_record(tmp_path, monkeypatch, capsys):
    import solvers.de

    monkeypatch.setattr(solvers.de, "solve_de", _boom)
    out_dir = tmp_path / "out"
    code = main(["compare", "--seeds", "1", "--objectives", "compact", "--points", "36", "--starts", "1",
                 "--no-paper-readings", "--out", str(out_dir), "--no-progress", "--jobs", "1"])  # the patch is in this process
    _, err = capsys.readouterr()
    assert code == 1
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith("ankle-design compare: error: 1 case raised (compact-de-seed0)")
    assert str(out_dir / "records") in err
    record = json.loads((out_dir / "records" / "compact-de-seed0.json").read_text())
    assert record["status"] == "error" and record["error"].startswith("RuntimeError: deliberate failure")
    assert record["traceback"].startswith("Traceback") and "_boom" in record["traceback"]
    ok = json.loads((out_dir / "records" / "compact-ipopt-seed0.json").read_text())
    assert ok["status"] == "ok" and ok["traceback"] is None  # the other cases still ran


def test_unexpected_exception_escaping_a_study_is_one_line(tmp_path, monkeypatch, capsys):
    """Past the per-case records (here: writing the outputs) the CLI's catch-all reports it."""
    import studies.compare.cli

    monkeypatch.setattr(studies.compare.cli, "run_study", _boom)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    code = main(["compare", "--seeds", "1", "--out", str(tmp_path / "out"), "--no-progress"])
    out, err = capsys.readouterr()
    _check_internal_error(code, out, err, "compare")
    assert "internal error" in err and ".traceback.txt" in err


def test_a_failed_reproduce_section_is_one_line_with_its_traceback_in_the_record(tmp_path, monkeypatch,
                                                                                 capsys):
    from studies.paper import job as reproduce

    from studies.paper.context import Section

    monkeypatch.setattr(reproduce, "SECTIONS", [*reproduce.SECTIONS, Section("broken", "A broken section", _boom)])
    code = main(["reproduce", "--quick", "--out", str(tmp_path), "--only", "broken", "--no-pdf",
                 "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 1
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith("ankle-design reproduce: error: section broken failed")
    record = json.loads((tmp_path / "records" / "broken.json").read_text())
    assert "deliberate failure" in record["traceback"] and record["traceback"].startswith("Traceback")


# --- the same ranges from Python: they live with the data ----------------------------------------

@pytest.mark.parametrize("make, words", [
    (lambda: LinkLengths.from_mm(280, 104, 235, 1e308), "LinkLengths.rocker_mm = 1e+308: must be > 0 and <= 2000 mm"),
    (lambda: LinkLengths(0.28, 0.104, 0.235, 2.5), "LinkLengths.rocker_m = 2.5: must be > 0 and <= 2 m"),
    (lambda: ExternalLoad(arm_m=1e6), "ExternalLoad.arm_m = 1000000.0: must be > 0 and <= 1 m"),
    (lambda: ExternalLoad(force_n=math.inf), "ExternalLoad.force_n = inf: must be finite"),
    (lambda: ExternalLoad(force_n=2e4), "ExternalLoad.force_n = 20000.0: must be > 0 and <= 10000 N"),
    (lambda: ProblemConfig(points=MAX_POINTS + 1), f"ProblemConfig.points = {MAX_POINTS + 1}: expected a whole number in 8..3600"),
    (lambda: ProblemConfig(upper_mm=1e308), "ProblemConfig.upper_mm = 1e+308"),
])
def test_python_api_refuses_the_same_values(make, words):
    with pytest.raises(DesignError) as exc:
        make()
    assert words in str(exc.value)


def test_the_largest_valid_values_are_accepted():
    assert LinkLengths.from_mm(2000, 2000, 2000, 2000).rocker_m == 2.0
    assert ExternalLoad(force_n=MAX_LOAD_FORCE_N, arm_m=MAX_LOAD_ARM_M).arm_m == 1.0
    assert ProblemConfig(points=MAX_POINTS).points == 3600


@pytest.mark.parametrize("command, target, argv", [
    ("analyze", "studies.analyze.analyze", ["--points", "36"]),
    ("robustness", "studies.robustness.cli.write_outputs", ["--objectives", "compact", "--solvers", "ipopt",
                                                        "--starts", "1", "--points", "36", "--jobs", "1"]),
])
def test_a_value_error_from_inside_a_valid_run_is_a_failure_not_bad_input(command, target, argv, tmp_path,
                                                                           monkeypatch, capsys):
    """Exit 2 promises the input was wrong: once prepare() accepted it, a ValueError from deep
    inside (numpy, a solver) is exit 1, like any other failure."""
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(f"{module}.{name}", _value_boom)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    code = main([command, *argv])
    out, err = capsys.readouterr()
    _check_internal_error(code, out, err, command)
    assert "internal error: ValueError" in err
