"""The seeded mutant samples of docs/MUTATION.md, and their per-module tallies.

Run from the project root (or the worktree the check runs in) after mutmut has generated
the mutants (``mutants/**/*.py.meta``). Two rounds, each a set of modules:

    python docs/mutation_sample.py sample --write             # round 1 (below), in place
    python docs/mutation_sample.py sample --round 2 --write   # round 2, in place
    mutmut run --max-children 1 $(python docs/mutation_sample.py names --round 2)
    python docs/mutation_sample.py tally --round 2

``sample`` lists "module pool-size mutant-name" lines. Round 1 (MODULES): each module's
mutant names (the patterns below), sorted, shuffled by one ``random.Random(SEED)`` in the
order of MODULES, the first PER_MODULE kept. Round 2 (MODULES_2): each module shuffled by
its own ``random.Random(f"{SEED_2}:{module}")``, the first PER_MODULE_2 kept, so that one
package's pool (its code changing) never moves another's sample. ``--write`` replaces that
round's lines of docs/mutation-sample.txt (round 2 with ``--module M``: only M's) and keeps
the rest; without it the draw is printed.
``configure --module M`` points the worktree's ``[tool.mutmut]`` at one package of round 2
(FILES_2, TESTS_2). ``names`` prints the sampled names (``--round``, ``--module``), ``tally`` the status of each
and the counts per module (equivalent mutants are the names listed under the "Equivalent"
headings of docs/MUTATION.md).
"""
from __future__ import annotations

import argparse
import collections
import fnmatch
import json
import pathlib
import random
import re
import sys
import time

SEED = 20261217
PER_MODULE = 35
SAMPLE_FILE = pathlib.Path(__file__).with_name("mutation-sample.txt")
DOC_FILE = pathlib.Path(__file__).with_name("MUTATION.md")

#: module -> the mutant-name patterns sampled (mutmut's names: ``module.x_function__mutmut_N``,
#: ``module.xǁClassǁmethod__mutmut_N``). The tolerance study: its computations (not the
#: plots, the file output and the command line); robustness: the functions from records to
#: rows, verdicts and their text.
MODULES = {
    "solvers.verify": ["solvers.verify.*"],
    "solvers.result": ["solvers.result.*"],
    "formulation.stress": ["formulation.stress.*"],
    "studies.paper.comparison": ["studies.paper.comparison.*", "studies.paper.table1.*", "studies.paper.markdown.*"],
    "formulation.patient": ["formulation.patient.*"],
    "solvers.multi_setting": ["solvers.multi_setting.*", "solvers.multi_setting_result.*", "solvers.multi_setting_pieces.*"],
    "solvers.sqp": ["solvers.sqp.*"],
    "studies.tolerance": [f"studies.tolerance.sampling.x_{f}__mutmut_*" for f in (
        "sigma_mm", "sample_errors", "monte_carlo", "_crank_rocker", "first_order", "exact_per_link_budget",
        "stats", "probability_at_least", "_identification_summary", "identification",
        "tolerance_for_probability", "fo_std")] + [f"studies.tolerance.x_{f}__mutmut_*" for f in (
        "_budget", "_monte_carlo", "_tolerance_class", "solve_case", "aggregate")]
    + ["studies.tolerance.xǁToleranceConfigǁ*"],
    "studies.robustness": [f"studies.robustness.summary.x_{f}__mutmut_*" for f in (
        "cluster_optima", "_quantile", "_finite", "row_key", "aggregate", "percent_text",
        "findings", "_failures")] + [f"studies.robustness.outputs.x_{f}__mutmut_*" for f in (
        "success_table_rows", "optima_table_rows")],
    "studies.binomial": ["studies.binomial.*"],  # the Wilson interval, moved out of robustness
}

SEED_2 = 20261221
PER_MODULE_2 = 40
#: The second round: the newer layers. The engine's records, keys, provenance and resume;
#: the cohort study, its device and its rows; the classical study's cases, summary, table and
#: option checks (not its figure, its file writing, its printed text or its reproduce section,
#: which the quick reproduce run judges, left out for its minute a mutant); the time ratio; and
#: the web app, the build pack, the accommodation study and the population data, whole.
MODULES_2 = {
    # the engine's atomic writer is solvers/atomic.py since the second round's run (at
    # b35176e it was studies/engine/atomic.py, the names of that run's sample), its JSON
    # conversion solvers/json_data.py (studies/engine/json_data.py at that run)
    "studies.engine": [f"studies.engine.{m}.*" for m in ("records", "provenance", "batch", "worker")]
    + ["solvers.atomic.*", "solvers.json_data.*"],
    "studies.patients": [f"studies.patients.{m}.*" for m in ("cohort", "device", "rows")],
    "studies.classical": ["studies.classical.xǁ*"]
    + [f"studies.classical.x_{f}__mutmut_*" for f in ("check_grid", "settings_key", "plan", "case_cost",
                                                       "family_starts", "solve_case", "run_study")]
    + [f"studies.classical.outputs.x_{f}__mutmut_*" for f in ("aggregate", "table_rows", "csv_text",
                                                               "published_example")],
    "formulation.time_ratio": ["formulation.time_ratio.*"],
    "ankle_design.web": ["ankle_design.web.*"],
    "studies.build": ["studies.build.*"],
    "studies.accommodation": ["studies.accommodation.*"],
    "formulation.population_data": ["formulation.population_data.*"],
}
ROUNDS = {1: MODULES, 2: MODULES_2}

#: Round 2, one package at a time (``configure --module M``): the files mutmut mutates and
#: the tests that judge them. A package's run then generates only its own mutants and its
#: clean run and stats cover only its own tests, so a package whose mutants reach nearly every
#: test (the engine) is measured on the tests written for it instead of the whole selection.
FILES_2 = {
    "studies.engine": ["studies/engine/records.py", "studies/engine/provenance.py", "studies/engine/batch.py",
                       "studies/engine/worker.py", "solvers/atomic.py", "solvers/json_data.py"],
    "studies.patients": ["studies/patients/cohort.py", "studies/patients/device.py", "studies/patients/rows.py"],
    "studies.classical": ["studies/classical/__init__.py", "studies/classical/outputs.py"],
    "formulation.time_ratio": ["formulation/time_ratio.py"],
    "ankle_design.web": ["ankle_design/web/*"],
    "studies.build": ["studies/build/*"],
    "studies.accommodation": ["studies/accommodation/*"],
    "formulation.population_data": ["formulation/population_data.py"],
}
TESTS_2 = {
    # the engine's: without the runs on a process pool or a Dask cluster (a mutant that loses a task's
    # results leaves those waiting until mutmut's time-out, 15 x their time; the pool test of
    # test_guard_engine_records.py judges that path with a 60 s wait of its own) and the SIGKILL run,
    # whose engine runs in a subprocess, out of the stats' sight
    "studies.engine": ["tests/studies/test_guard_engine_records.py", "tests/studies/test_engine.py",
                       "tests/studies/test_guard_records.py", "tests/studies/test_tolerance_engine.py",
                       "tests/studies/test_cohort_device_engine.py",
                       "--deselect", "tests/studies/test_engine.py::test_a_local_process_pool_gives_the_same_records",
                       "--deselect", "tests/studies/test_engine.py::test_two_studies_on_one_pool_give_each_its_own_records",
                       "--deselect", "tests/studies/test_engine.py::test_a_dask_local_cluster_gives_the_same_records",
                       "--deselect", "tests/studies/test_tolerance_engine.py::test_records_or_none_and_one_or_two_processes_give_the_same_result",
                       "--deselect", "tests/studies/test_tolerance_engine.py::test_sigkill_part_way_then_the_same_command_ends_with_the_uninterrupted_result",
                       "--deselect", "tests/studies/test_cohort_device_engine.py::test_in_process_records_and_two_processes_give_the_same_device"],
    "studies.patients": ["tests/studies/test_patients.py", "tests/studies/test_patient_cohort.py",
                         "tests/studies/test_cohort_device_engine.py", "tests/studies/test_guard_cohort.py",
                         "tests/studies/test_guard_exit_codes.py", "tests/studies/test_patients_time_ratio.py",
                         "tests/studies/test_guard_patients_rows.py",
                         "--deselect", "tests/studies/test_patients.py::test_sweep_with_redesign_gives_each_patient_the_device_a_cold_solve_gives",
                         "--deselect", "tests/studies/test_patients.py::test_sweep_heat_maps"],
    "studies.classical": ["tests/studies/test_classical.py", "tests/studies/test_guard_edges.py",
                          "tests/studies/test_guard_classical_outputs.py",
                          "tests/studies/test_guard_exit_codes.py"],
    "formulation.time_ratio": ["tests/formulation/test_time_ratio.py", "tests/solvers/test_time_ratio_nlp.py",
                               "tests/studies/test_patients_time_ratio.py", "tests/studies/test_guard_edges.py"],
    # the web app: not test_build_web.py (a redesign and a build pack in a worker, past the server's 30 s limit
    # at load 10-14: a 504 that failed the stats run); test_guard_web_tasks.py judges the build request in process
    "ankle_design.web": ["tests/web/test_web_api.py", "tests/web/test_web_serve.py", "tests/web/test_web_accommodation.py",
                         "tests/web/test_web_security.py", "tests/web/test_web_fuzz.py",
                         "tests/web/test_web_patient_request.py", "tests/web/test_guard_web_tasks.py",
                         "tests/web/test_guard_web_inputs.py"],
    # without test_build_json's two accommodation-study tests (the study run for a device file, ~1 min; the
    # same format and paths judged in-process by test_guard_build_rules2) and test_guard_edges (no build code)
    "studies.build": ["tests/studies/test_build.py", "tests/studies/test_build_cad.py", "tests/studies/test_build_rules.py",
                      "tests/studies/test_build_json.py", "tests/studies/test_guard_build_text.py",
                      "tests/studies/test_guard_build_rules2.py",
                      "--deselect", "tests/studies/test_build_json.py::test_the_accommodation_device_has_one_crank_hole_per_setting",
                      "--deselect", "tests/studies/test_build_json.py::test_an_accommodation_optimisers_k_setting_device"],
    "studies.accommodation": ["tests/studies/test_accommodation.py", "tests/studies/test_accommodation_check.py",
                              "tests/studies/test_accommodation_population.py", "tests/studies/test_accommodation_settings.py",
                              "tests/studies/test_accommodation_uncertainty.py", "tests/studies/test_accommodation_verdicts.py",
                              "tests/studies/test_accommodation_invariance.py", "tests/studies/test_guard_edges.py",
                              "tests/studies/test_guard_accommodation_figures.py",
                              "tests/studies/test_guard_accommodation_outputs.py", "tests/project/test_help_golden.py"],
    "formulation.population_data": ["tests/formulation/test_population.py", "tests/studies/test_accommodation_population.py",
                                    "tests/formulation/test_guard_population_data.py"],
}


def _toml_list(items) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def configure(module: str, pyproject: pathlib.Path = pathlib.Path("pyproject.toml")) -> None:
    """Point ``[tool.mutmut]`` of ``pyproject`` (the check's private worktree, never the
    project's own file) at one package: its files and its tests only."""
    text = pyproject.read_text()
    start = text.index("[tool.mutmut]")
    nxt = re.search(r"^\[", text[start + 1:], re.M)
    end = len(text) if nxt is None else start + 1 + nxt.start()
    block = "\n".join([
        "[tool.mutmut]",
        f"# configured by docs/mutation_sample.py configure --module {module}",
        'source_paths = ["formulation", "solvers", "studies", "ankle_design"]',
        f"only_mutate = {_toml_list(FILES_2[module])}",
        'pytest_add_cli_args = ["-x", "-q", "-p", "no:cacheprovider", "-n", "0"]',
        f"pytest_add_cli_args_test_selection = {_toml_list(TESTS_2[module])}",
    ]) + "\n"
    pyproject.write_text(text[:start] + block + text[end:])


def _meta_codes() -> dict:
    codes = {}
    for meta in sorted(pathlib.Path("mutants").rglob("*.py.meta")):
        for _ in range(50):  # mutmut may be writing the file
            try:
                codes.update(json.loads(meta.read_text())["exit_code_by_key"])
                break
            except json.JSONDecodeError:
                time.sleep(0.1)
    return codes


def _pool(names, patterns) -> list[str]:
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in patterns)]


def sample(seed: int = SEED, per_module: int = PER_MODULE) -> list[tuple[str, int, str]]:
    """Round 1's draw."""
    names = sorted(_meta_codes())
    rng = random.Random(seed)
    out = []
    for module, patterns in MODULES.items():
        pool = _pool(names, patterns)
        rng.shuffle(pool)
        out += [(module, len(pool), n) for n in pool[:per_module]]
    return out


def sample_2(seed: int = SEED_2, per_module: int = PER_MODULE_2, modules=None) -> list[tuple[str, int, str]]:
    """Round 2's draw: each module (of ``modules``, default all) on its own stream."""
    names = sorted(_meta_codes())
    out = []
    for module, patterns in MODULES_2.items():
        if modules is None or module in modules:
            pool = _pool(names, patterns)
            random.Random(f"{seed}:{module}").shuffle(pool)
            out += [(module, len(pool), n) for n in pool[:per_module]]
    return out


HEADERS = {1: "# docs/mutation_sample.py sample: seed {seed}, {per} per module; module, mutants of the module "
               "(the pool), mutant",
           2: "# round 2 (docs/mutation_sample.py sample --round 2): seed {seed}, {per} per module, each module its "
               "own stream; module, pool, mutant"}


def write_round(round_: int, rows, seed: int, per: int, modules=None) -> None:
    """Replace one round's lines of the sample file (only ``modules``' with ``modules``), the
    other round's kept."""
    drawn = set(ROUNDS[round_]) if modules is None else set(modules)
    head = HEADERS[round_].split(":")[0]
    kept = [line for line in SAMPLE_FILE.read_text().splitlines()
            if not (line.split(" ", 1)[0] in drawn or line.startswith(head))]
    other = [line for line in kept if not line.startswith("#") and line.split(" ", 1)[0] not in ROUNDS[round_]]
    mine = [line for line in kept if line not in other and not line.startswith("#")]
    blocks = {round_: [HEADERS[round_].format(seed=seed, per=per), *mine, *(f"{m} {pool} {n}" for m, pool, n in rows)],
              3 - round_: [line for line in kept if line.startswith("#")] + other}
    SAMPLE_FILE.write_text("\n".join(blocks[1] + blocks[2]) + "\n")


def read_sample(module: str | None = None, round_: int | None = None) -> list[tuple[str, str]]:
    rows = [line.split() for line in SAMPLE_FILE.read_text().splitlines() if line and not line.startswith("#")]
    return [(m, n) for m, _, n in rows if module in (None, m) and (round_ is None or m in ROUNDS[round_])]


def equivalent_names() -> set:
    """Mutant names written in the "Equivalent" lists of docs/MUTATION.md (``name``: reason)."""
    text = DOC_FILE.read_text(encoding="utf-8")
    parts = [part.split("\n## ", 1)[0].split("\n### ", 1)[0] for part in text.split("### Equivalent")[1:]]
    return {n for part in parts for n in re.findall(r"`([a-z_.]+\.x[^`\s]*__mutmut_\d+)`", part)}


def tally(module: str | None = None, quiet: bool = False, round_: int | None = None) -> dict:
    from mutmut.stats import status_by_exit_code

    codes, equivalent = _meta_codes(), equivalent_names()
    table = collections.defaultdict(collections.Counter)
    for m, name in read_sample(module, round_):
        status = status_by_exit_code[codes.get(name)]
        if status == "survived" and name in equivalent:
            status = "equivalent"
        table[m][status] += 1
        if status != "killed" and not quiet:
            print(status, name)
    print("| module | sampled | killed | timeout | survived | equivalent | kill rate |")
    print("|---|---|---|---|---|---|---|")
    for m, c in table.items():
        n = sum(c.values())
        live = n - c["equivalent"]
        rate = f"{100 * c['killed'] / live:.1f} %" if live else "-"
        other = n - sum(c[k] for k in ("killed", "timeout", "survived", "equivalent"))
        extra = f" ({other} not run)" if other else ""
        print(f"| {m} | {n}{extra} | {c['killed']} | {c['timeout']} | {c['survived']} | {c['equivalent']} | {rate} |")
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", choices=("sample", "names", "tally", "configure"))
    ap.add_argument("--round", type=int, choices=tuple(ROUNDS), default=None,
                    help="sample: which round to draw (default 1); names, tally: only its modules")
    ap.add_argument("--seed", type=int, default=None, help=f"default: {SEED} (round 1), {SEED_2} (round 2)")
    ap.add_argument("--per-module", type=int, default=None,
                    help=f"default: {PER_MODULE} (round 1), {PER_MODULE_2} (round 2)")
    ap.add_argument("--module", help="one module of the round (names, tally; sample --round 2; configure)")
    ap.add_argument("--write", action="store_true", help="sample: replace the round's lines of the sample file")
    ap.add_argument("--quiet", action="store_true", help="tally: the table only")
    args = ap.parse_args(argv)
    if args.command == "sample":
        round_ = args.round or 1
        seed = args.seed or (SEED, SEED_2)[round_ - 1]
        per = args.per_module or (PER_MODULE, PER_MODULE_2)[round_ - 1]
        modules = None if args.module is None else [args.module]
        rows = sample(seed, per) if round_ == 1 else sample_2(seed, per, modules)
        if args.write:
            write_round(round_, rows, seed, per, modules if round_ == 2 else None)
        else:
            print(HEADERS[round_].format(seed=seed, per=per))
            for m, pool, n in rows:
                print(m, pool, n)
    elif args.command == "configure":
        if args.module not in FILES_2:
            ap.error(f"configure: --module {args.module!r} is not one of {', '.join(FILES_2)}")
        configure(args.module)
    elif args.command == "names":
        print("\n".join(n for _, n in read_sample(args.module, args.round)))
    else:
        tally(args.module, args.quiet, args.round)
    return 0


if __name__ == "__main__":
    sys.exit(main())
