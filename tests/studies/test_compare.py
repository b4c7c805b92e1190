"""The NLP-versus-DE study: plan, one JSON record per case, resumption (a rerun skips the
finished cases, an interrupted or stale one reruns), the outputs (CSV, LaTeX, figures,
summary.json), the findings as a pure function of the records, the CLI and the reproduce
hook."""
from __future__ import annotations

import csv
import json
import math

import pytest

from studies import cli, compare, engine

from studies.paper import job as reproduce
from studies.compare import CompareConfig, Case
from studies.compare.outputs import CSV_COLUMNS, write_outputs
from studies.compare.summary import AGREE_RTOL, aggregate

TINY = CompareConfig(seeds=(0,), objectives=("compact", "paper"), points=36, ipopt_starts=1, de_maxiter=400,
                     de_tol=1e-5, de_popsize=8, jobs=1)


def test_plan_counts_and_names():
    cases = compare.plan(CompareConfig(seeds=(0, 1, 2), objectives=("paper", "torque")))
    per = {(c.objective, c.solver) for c in cases}
    # per seed: ipopt, ipopt-exchange, de; one ipopt-band; for paper the two readings per seed
    assert len([c for c in cases if c.objective == "paper"]) == 3 * 3 + 1 + 3 * 2
    assert len([c for c in cases if c.objective == "torque"]) == 3 * 3 + 1
    assert len(compare.plan(CompareConfig(seeds=(0, 1, 2), objectives=("torque",), exchange=False))) == 3 * 2 + 1
    assert ("torque", "de-paper-printed") not in per and ("paper", "de-paper-intended") in per
    assert len({c.name for c in cases}) == len(cases)


def test_config_is_validated():
    with pytest.raises(ValueError, match="seeds"):
        CompareConfig(seeds=())
    with pytest.raises(ValueError, match="objectives"):
        CompareConfig(objectives=("fastest",))
    with pytest.raises(ValueError, match="ground_mm"):
        CompareConfig(ground_mm=50.0)
    with pytest.raises(ValueError, match="points"):
        CompareConfig(points=2)


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    first = compare.run_study(TINY, out)
    summary = write_outputs(aggregate(first.records, TINY), TINY, out, records=first.records, dpi=40)
    return out, first, summary


def test_every_case_has_a_record(tiny_study):
    out, first, _ = tiny_study
    names = {c.name for c in compare.plan(TINY)}
    assert first.ran == len(names) and first.reused == 0
    files = {p.stem for p in (out / "records").glob("*.json")}
    assert files == names
    rec = json.loads((out / "records" / "compact-de-seed0.json").read_text())
    assert rec["status"] == "ok" and rec["case"] == {"objective": "compact", "solver": "de", "seed": 0}
    assert rec["settings_key"] == compare.settings_key(TINY) and rec["versions"]["scipy"]
    assert rec["code_version"] == engine.code_version("studies.compare") and rec["traceback"] is None
    assert rec["result"]["solver"] == "de" and rec["result"]["lengths_mm"][0] == 280.0
    assert "lam_g" not in rec["result"]["extra"]  # IPOPT's multipliers are not kept
    assert not list(out.rglob(".*.json"))  # no temporary file of an atomic write left behind


def test_outputs_are_written(tiny_study):
    out, first, summary = tiny_study
    rows = list(csv.DictReader((out / "cases.csv").open()))
    assert len(rows) == len(first.records) and set(rows[0]) == set(CSV_COLUMNS)
    tex = (out / "nlp_vs_de.tex").read_text()
    assert "\\begin{table}" in tex and "tab:nlp_vs_de" in tex and "ground link fixed at 280 mm" in tex
    paper_tex = (out / "paper_de.tex").read_text()
    assert "280/104/235/164 (paper)" in paper_tex and " intended " in paper_tex and "tab:paper_de" in paper_tex
    for stem in ("designs", "objective_vs_time"):
        assert (out / f"{stem}.png").read_bytes().startswith(b"\x89PNG")
        assert (out / f"{stem}.pdf").read_bytes().startswith(b"%PDF")
    saved = json.loads((out / "summary.json").read_text())
    assert saved["findings"] == summary["findings"] and "compact" in saved["headline"]
    assert all((out / f).is_file() for f in saved["files"])


def test_solvers_agree_on_compact_and_paper_readings_fail_honestly(tiny_study):
    _, _, summary = tiny_study
    rows = {(r["objective"], r["solver"]): r for r in summary["rows"]}
    ip, de_row = rows[("compact", "ipopt")], rows[("compact", "de")]
    assert ip["verified"] == 1 and de_row["verified"] == 1
    assert de_row["best"] == pytest.approx(ip["best"], rel=AGREE_RTOL)
    assert de_row["median_distance_mm"] < 1.0
    assert rows[("paper", "de-paper-printed")]["verified"] == 0  # a singular linkage, verified infeasible
    assert any("de-paper-printed recovers the paper's 280/104/235/164 mm in 0 of 1" in f
               for f in summary["findings"])


def test_rerun_skips_finished_cases(tiny_study):
    out, first, _ = tiny_study
    before = {p.name: p.read_bytes() for p in (out / "records").glob("*.json")}
    again = compare.run_study(TINY, out)
    assert again.ran == 0 and again.reused == len(before)
    assert {p.name: p.read_bytes() for p in (out / "records").glob("*.json")} == before
    assert [r["name"] for r in again.records] == [r["name"] for r in first.records]


def test_interrupted_and_stale_records_rerun(tiny_study, tmp_path):
    out, _, _ = tiny_study
    for p in (out / "records").glob("*.json"):
        (tmp_path / "records").mkdir(exist_ok=True)
        (tmp_path / "records" / p.name).write_bytes(p.read_bytes())
    (tmp_path / "records" / "compact-de-seed0.json").write_text('{"status": "ok", "trunc')  # cut off
    stale = json.loads((tmp_path / "records" / "compact-ipopt-seed0.json").read_text())
    stale["settings_key"] = "another-setting"
    (tmp_path / "records" / "compact-ipopt-seed0.json").write_text(json.dumps(stale))
    again = compare.run_study(TINY, tmp_path)
    assert again.ran == 2
    assert json.loads((tmp_path / "records" / "compact-de-seed0.json").read_text())["status"] == "ok"


def _record(objective, solver, seed, fun, x, success=True, violation=1e-9, wall=1.0, nfev=10):
    return {"name": Case(objective, solver, seed).name, "status": "ok",
            "case": {"objective": objective, "solver": solver, "seed": seed},
            "result": {"fun": fun, "lengths_mm": x, "success": success, "max_violation": violation,
                       "wall_time_s": wall, "nfev": nfev, "extra": {}}}


def test_findings_are_a_pure_function_of_the_records():
    config = CompareConfig(seeds=(0, 1), objectives=("compact",), paper_readings=False)
    x = [280.0, 100.0, 235.0, 158.0]
    base = [_record("compact", "ipopt", s, 772.8645, x, wall=0.2) for s in (0, 1)]
    # DE better beyond what the band buys: a better basin, reported as a finding
    better = base + [_record("compact", "de", s, 770.0, [280.0, 100.0, 230.0, 160.0], wall=4.0) for s in (0, 1)] \
        + [_record("compact", "ipopt-band", 0, 772.8643, x)]
    s1 = aggregate(better, config)
    assert s1 == aggregate(better, config)
    text = " ".join(s1["findings"])
    assert "FINDING compact: DE finds a better point than IPOPT" in text and "better basin" in text
    assert s1["headline"]["compact"]["wall_time_ratio_de_over_ipopt"] == pytest.approx(20.0)
    # a gain within the band's reach is said to be the band's
    banded = base + [_record("compact", "de", 0, 772.80, x), _record("compact", "ipopt-band", 0, 772.79, x)]
    assert "what the band buys" in " ".join(aggregate(banded, config)["findings"])
    # equal, and IPOPT better, and a DE failure counted
    equal = base + [_record("compact", "de", 0, 772.8645, x), _record("compact", "de", 1, 800.0, x, success=False,
                                                                      violation=0.3)]
    t = " ".join(aggregate(equal, config)["findings"])
    assert "reach the same objective" in t and "1 of 2 designs that are not verified" in t
    worse = base + [_record("compact", "de", 0, 780.0, x)]
    assert "IPOPT is better than DE" in " ".join(aggregate(worse, config)["findings"])
    rows = {r["solver"]: r for r in aggregate(equal, config)["rows"]}
    assert rows["de"]["verified"] == 1 and rows["de"]["max_violation"] == pytest.approx(0.3)
    assert rows["de"]["best"] == rows["de"]["median"] == pytest.approx(772.8645)
    assert math.isfinite(rows["ipopt"]["median_wall_time_s"])


def test_cli_compare(tmp_path, capsys):
    out = tmp_path / "cli"
    argv = ["compare", "--seeds", "1", "--objectives", "compact", "--points", "36", "--starts", "1",
            "--de-maxiter", "300", "--de-tol", "1e-5", "--out", str(out), "--no-progress"]
    # DE stopped at 300 generations (tol 1e-5) ends unverified: the run says so, exit 1
    assert cli.main(argv) == 1
    captured = capsys.readouterr()
    text = captured.out
    # ipopt, ipopt-exchange, de, ipopt-band
    assert "compare: 4 cases (4 run, 0 reused)" in text and "ground link fixed at 280 mm" in text
    assert "rows without a verified design: 1 (compact/de)" in captured.err
    assert cli.main(argv) == 1 and "(0 run, 4 reused)" in capsys.readouterr().out
    assert cli.main(["compare", "--seeds", "0", "--out", str(out)]) == 2
    assert "--seeds" in capsys.readouterr().err


def test_reproduce_hook_is_registered():
    names = [s.name for s in reproduce.SECTIONS]
    assert "nlp_vs_de" in names
    section = reproduce.SECTIONS[names.index("nlp_vs_de")]
    assert section.resolve() is compare.reproduce_section
