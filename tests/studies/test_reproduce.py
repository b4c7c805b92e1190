"""`ankle-design reproduce --quick` end to end in a temporary directory: every output is
written and non-empty, report.tex inputs every table and figure and compiles, the headline
numbers in summary.json are the model's, a failed section is reported and not hidden."""
from __future__ import annotations

import dataclasses
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from formulation.cycle import analyze
from formulation.design import Design
from formulation.singularity import eigenvalues
from studies import cli
from studies.reporting import figures
from studies.paper import job as reproduce
from studies.paper import context as reproduce_context
from studies.paper.context import Section
from studies.config import ReproduceConfig
from studies.reporting.report import compile_report

HAVE_PDFLATEX = shutil.which("pdflatex") is not None
NO_PDFLATEX = "pdflatex is not on PATH (CI installs texlive-latex-base and texlive-latex-recommended; see .ci/run)"

EXPECTED_TABLES = {"scorecard", "kinematics", "statics_singularity", "table1", "table2", "prototype"}
EXPECTED_FIGURES = {"rocker_angle", "transmission_angle", "mechanism_poses", "input_torque", "eigenvalues"}


def test_quick_run_succeeds(quick_run):
    out, code, summary = quick_run
    assert code == 0, summary["sections"]
    assert summary["status"] == "ok" and summary["quick"] is True
    assert all(s["status"] == "ok" for s in summary["sections"].values())
    assert list(summary["sections"]) == [s.name for s in reproduce.SECTIONS]


def test_every_output_is_written_and_non_empty(quick_run):
    out, _, summary = quick_run
    for rel in summary["files"]:
        if rel == "report.pdf" and not HAVE_PDFLATEX:
            continue
        path = out / rel
        assert path.is_file() and path.stat().st_size > 0, rel
    assert {p.stem for p in (out / "tables").glob("*.tex")} >= EXPECTED_TABLES
    for name in EXPECTED_FIGURES:
        assert (out / "figures" / f"{name}.png").read_bytes().startswith(b"\x89PNG")
        assert (out / "figures" / f"{name}.pdf").read_bytes().startswith(b"%PDF")
    assert (out / "figures" / "mechanism_cycle.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    # no temporary file of an atomic write is left behind
    assert not [p for p in out.rglob(".*") if p.is_file() and ".latex-build" not in p.parts]


def test_report_inputs_every_table_and_figure(quick_run):
    out, _, summary = quick_run
    tex = (out / "report.tex").read_text()
    inputs = set(re.findall(r"\\input\{([^}]*)\}", tex))
    graphics = set(re.findall(r"\\includegraphics\[[^]]*\]\{([^}]*)\}", tex))
    assert inputs == {f for f in summary["files"] if f.startswith("tables/")}
    assert graphics == {f for f in summary["files"] if f.startswith("figures/") and f.endswith(".pdf")}
    for pkg in ("booktabs", "graphicx", "float"):
        assert f"\\usepackage{{{pkg}}}" in tex


@pytest.mark.skipif(not HAVE_PDFLATEX, reason=NO_PDFLATEX)
def test_report_compiles_with_pdflatex(quick_run):
    out, _, summary = quick_run
    assert summary["report"]["status"] == "compiled", summary["report"]["message"]
    assert (out / "report.pdf").read_bytes().startswith(b"%PDF")
    log = (out / "report.log").read_text(errors="replace")
    assert "LaTeX Warning: Reference" not in log and "undefined" not in log.lower()


def test_headline_numbers_are_the_models(quick_run):
    _, _, summary = quick_run
    h = summary["headline"]
    cfg = ReproduceConfig(quick=True)
    a = analyze(Design(), points=cfg.grid_points)
    assert h["kinematics"]["points"] == cfg.grid_points
    assert h["kinematics"]["rocker_range_deg"] == pytest.approx(a.rocker_range_deg, abs=1e-12)
    assert h["kinematics"]["rocker_extremes_deg"] == pytest.approx(list(a.rocker_extremes_deg), abs=1e-12)
    assert h["kinematics"]["rocker_extremes_interior_deg"] == pytest.approx(
        list(a.rocker_extremes_interior_deg), abs=1e-12)
    assert h["kinematics"]["transmission_angle_extremes_deg"] == pytest.approx(
        list(a.transmission_angle_extremes_deg), abs=1e-12)
    assert h["kinematics"]["range_error_vs_target_pct"] == pytest.approx(
        100 * abs(a.rocker_range_deg - 80.0) / 80.0, abs=1e-12)
    assert h["kinematics"]["loop_closure_max_abs_diff_deg"] < 1e-8
    assert h["statics"]["max_input_torque_nm"] == pytest.approx(a.max_input_torque_nm, rel=1e-12)
    assert h["statics"]["max_hand_torque_nm"] == pytest.approx(a.max_hand_torque_nm, rel=1e-12)
    assert h["statics"]["min_eigen_margin"] == pytest.approx(float(np.min(a.eigen_margin)), rel=1e-12)
    assert h["statics"]["min_jacobian_margin"] == pytest.approx(float(np.min(a.jacobian_margin)), rel=1e-12)
    ev = eigenvalues(np.radians(a.theta2_deg), np.radians(a.theta3_deg), np.radians(a.theta4_deg))
    assert h["statics"]["varying_eigenvalue_count"] == int(np.sum(np.ptp(ev, axis=0) > 1e-9)) == 2
    for link, sigma in a.max_stress_pa().items():
        assert h["stress"]["max_stress_mpa"][link] == pytest.approx(sigma / 1e6, rel=1e-12)
    assert h["stress"]["allowable_stress_mpa"] == pytest.approx(276.0 / 1.5)
    # the prototype's statistics from Table 2's 18 rows
    assert h["prototype"]["measured_mean_deg"] == pytest.approx(84.00, abs=0.005)
    assert h["prototype"]["measured_std_deg"] == pytest.approx(2.36, abs=0.005)
    assert h["prototype"]["model_range_deg"] == pytest.approx(a.rocker_range_deg, abs=1e-12)


def test_paper_comparisons_are_recorded_and_counted(quick_run):
    _, _, summary = quick_run
    rows = summary["paper_vs_ours"]
    assert rows and all({"section", "quantity", "paper", "ours", "unit", "reproduced", "note"} <= set(r)
                        for r in rows)
    total = summary["scorecard"][-1]
    assert total["section"] == "all" and total["rows"] == len(rows)
    assert total["reproduced"] == sum(r["reproduced"] for r in rows)
    range_row = next(r for r in rows if r["quantity"].startswith("rocker range"))
    assert range_row["paper"] == 79.69 and range_row["reproduced"] is True


def test_every_table_is_input_by_the_report_and_every_figure_written_both_ways(quick_run):
    """Each section's tables are written and \\input by the report, its figures written as .png
    and .pdf: what the second stage (tables/tube_sizing.tex) and the NLP-versus-DE section
    (tables/nlp_vs_de.tex, figures/designs) were added to the job to write among them."""
    out, _, summary = quick_run
    tex = (out / "report.tex").read_text()
    inputs = set(re.findall(r"\\input\{([^}]*)\}", tex))
    tables = [f for f in summary["files"] if f.startswith("tables/") and f.endswith(".tex")]
    assert {"tables/tube_sizing.tex", "tables/nlp_vs_de.tex"} <= set(tables)
    for rel in tables:
        assert rel in inputs, rel
        body = (out / rel).read_text()
        assert "\\begin{table}" in body or "\\begin{tabular}" in body, rel
    stems = {f.rsplit(".", 1)[0] for f in summary["files"] if f.startswith("figures/") and f.endswith((".png", ".pdf"))}
    assert "figures/designs" in stems
    for stem in stems:
        assert {f"{stem}.png", f"{stem}.pdf"} <= set(summary["files"]), stem
        assert (out / f"{stem}.png").read_bytes().startswith(b"\x89PNG")


def test_rerun_overwrites_cleanly(quick_run, tmp_path):
    # on a copy: the session's quick run is read by other tests (its tables by the golden test)
    out = tmp_path / "results"
    shutil.copytree(quick_run[0], out)
    before = (out / "tables" / "table2.tex").read_text()
    code = cli.main(["reproduce", "--quick", "--out", str(out), "--only", "prototype",
                     "--no-pdf", "--no-progress"])
    assert code == 0
    assert (out / "tables" / "table2.tex").read_text() == before
    again = json.loads((out / "summary.json").read_text())
    assert list(again["sections"]) == ["prototype"]
    assert again["report"]["status"] == "skipped"
    assert not [p for p in out.rglob(".*") if p.is_file() and ".latex-build" not in p.parts]


def test_a_failing_section_is_reported_not_raised(tmp_path, monkeypatch, capsys):
    def broken(ctx):
        ctx.summary["before"] = 1.0
        raise RuntimeError("deliberate failure")

    monkeypatch.setattr(reproduce, "SECTIONS", [*reproduce.SECTIONS, Section("broken", "A broken section", broken),
                                                Section("late", "A lazily imported section",
                                                        "studies.nonexistent_module:fn")])
    code = cli.main(["reproduce", "--quick", "--out", str(tmp_path), "--only", "broken", "late",
                     "prototype", "--no-pdf", "--no-progress"])
    assert code == 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert summary["sections"]["broken"]["error"] == "RuntimeError: deliberate failure"
    assert "ModuleNotFoundError" in summary["sections"]["late"]["error"]
    assert summary["sections"]["prototype"]["status"] == "ok"  # the others still ran
    record = json.loads((tmp_path / "records" / "broken.json").read_text())
    assert record["status"] == "error" and "deliberate failure" in record["traceback"]  # the engine's record
    assert "This section failed" in (tmp_path / "report.tex").read_text()
    assert "deliberate failure" in capsys.readouterr().out


#: A tiny study on 2 processes, for the prefetch test (reproduce's own are minutes long).
def tiny_study(rconfig, out_dir):
    from pathlib import Path

    from studies.robustness import RobustnessConfig, Variant

    config = RobustnessConfig(objectives=("compact",), solvers=("ipopt", "de"), starts=3, de_starts=2,
                              de_maxiter=60, de_popsize=6, de_tol=1e-4, variants=(Variant(points=36),), jobs=2)
    return "studies.robustness", config, Path(out_dir) / "data" / "tiny"


def tiny_section(ctx):
    from studies import engine

    study, config, data_dir = tiny_study(ctx.config, ctx.out_dir)
    outcome = ctx.prefetched(study) or engine.run(study, config, data_dir)
    ctx.summary.update({"ran": outcome.ran, "reused": outcome.reused,
                        "results": [engine.comparable(r) for r in outcome.records]})


def test_prefetched_studies_give_the_sections_the_same_outcome(tmp_path, monkeypatch):
    """A section in PREFETCH has its study started ahead on the pool while the other
    sections run, runs last, and gets the outcome it would have made itself; the report
    keeps the plan's order."""
    from studies import engine

    monkeypatch.setattr(reproduce, "SECTIONS", [reproduce.SECTIONS[0], Section("tiny", "A tiny study", tiny_section),
                                                *reproduce.SECTIONS[1:]])
    monkeypatch.setattr(reproduce, "PREFETCH", {"tiny": f"{__name__}:tiny_study"})
    config = ReproduceConfig(out_dir=str(tmp_path / "pre"), quick=True, compile_pdf=False)
    summary = reproduce.reproduce(config, only=["kinematics", "tiny", "prototype"], progress=False)
    assert summary["status"] == "ok" and list(summary["sections"]) == ["kinematics", "tiny", "prototype"]
    assert summary["prefetch"]["sections"] == ["tiny"] and summary["prefetch"]["wall_time_s"] > 0
    assert summary["prefetch"]["executor"] == f"2 local processes (nice +{reproduce_context.PREFETCH_NICE})"
    study, tiny, _ = tiny_study(config, tmp_path)
    alone = engine.run(study, dataclasses.replace(tiny, jobs=1), tmp_path / "alone")
    got = summary["headline"]["tiny"]
    assert got["ran"] == len(alone.records) and got["reused"] == 0
    strip = lambda recs: [{k: v for k, v in r.items() if k != "config"} for r in recs]  # noqa: E731 (jobs)
    assert strip(got["results"]) == strip(json.loads(json.dumps([engine.comparable(r) for r in alone.records])))
    monkeypatch.setattr(reproduce, "PREFETCH", {})  # without it: the section runs the study itself
    again = reproduce.reproduce(dataclasses.replace(config, out_dir=str(tmp_path / "plain")), only=["tiny"],
                                progress=False)
    assert "prefetch" not in again and strip(again["headline"]["tiny"]["results"]) == strip(got["results"])


def test_unknown_section_name_exits_2(tmp_path, capsys):
    code = cli.main(["reproduce", "--out", str(tmp_path), "--only", "nope", "--no-progress"])
    assert code == 2
    assert "nope" in capsys.readouterr().err


def test_help_lists_every_option_with_its_default(capsys):
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    text = capsys.readouterr().out
    for option in ("--out", "--quick", "--config", "--points", "--only", "--no-pdf", "--no-progress"):
        assert option in text
    assert "results/" in text and "default" in text


def test_compile_failure_is_a_status_not_an_exception(tmp_path):
    if not HAVE_PDFLATEX:
        pytest.skip(NO_PDFLATEX)
    tex = tmp_path / "bad.tex"
    tex.write_text("\\documentclass{article}\\begin{document}\\undefinedmacro\\end{document}\n")
    status = compile_report(tex)
    assert status.status == "failed" and not status.ok
    assert "Undefined control sequence" in status.message
    assert status.log == "bad.log" and (tmp_path / "bad.log").is_file()
    assert not (tmp_path / "bad.pdf").exists()


def test_compile_without_pdflatex_is_skipped(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    tex = tmp_path / "r.tex"
    tex.write_text("x")
    status = compile_report(tex)
    assert status.status == "skipped" and status.ok and "pdflatex" in status.message


def test_designs_side_by_side_figure(tmp_path):
    paths = figures.plot_designs({"paper (DE)": [280, 104, 235, 164], "NLP": [250, 90, 220, 170]},
                                 tmp_path / "designs", dpi=60)
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert all(p.stat().st_size > 0 for p in paths)
    with pytest.raises(ValueError, match="not a crank-rocker"):
        figures.plot_designs({"bad": [100, 150, 120, 130]}, tmp_path / "bad")
    with pytest.raises(ValueError, match="four positive lengths"):
        figures.plot_designs({"short": [1, 2, 3]}, tmp_path / "bad")


@pytest.mark.parametrize("section", sorted(reproduce.PREFETCH))
def test_each_prefetched_section_names_a_study_the_engine_can_run(section, tmp_path):
    """The full job hands these studies to the engine ahead of their sections (never under
    --quick): each must name a module with the study shape, or the section fails."""
    import importlib

    from studies.config import ReproduceConfig

    module, _, attr = reproduce.PREFETCH[section].partition(":")
    study, config, data_dir = getattr(importlib.import_module(module), attr)(ReproduceConfig(), tmp_path)
    shape = importlib.import_module(study)
    assert all(callable(getattr(shape, hook, None)) for hook in ("plan", "solve_case", "settings_key")), study
    assert shape.plan(config) and Path(data_dir).is_relative_to(tmp_path)


def test_the_structures_compiled_ahead_are_ones_the_quick_run_loaded(quick_run):
    """Every library ``reproduce`` compiles ahead for a section (reproduce.COMPILE_AHEAD) is one the
    job's solvers loaded: a structure listed wrongly (another grid, another objective) would be
    compiled for nothing while the section compiled its own on the main process's path."""
    from solvers import compiled

    _, code, summary = quick_run
    assert code == 0 and summary["quick"] is True
    cc = compiled.compiler()
    listed = []
    for name, target in reproduce.COMPILE_AHEAD.items():
        for problem, multi_setting in Section(name, "", target).resolve()(ReproduceConfig(quick=True)):
            listed += [str(compiled.library_path(compiled.generated_code(f), cc))
                       for f in compiled.structure_functions(problem, multi_setting)]
    assert len(listed) >= 3
    assert set(listed) <= set(compiled._loaded), sorted(set(listed) - set(compiled._loaded))
