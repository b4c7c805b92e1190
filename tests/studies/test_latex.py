"""LaTeX table fragments (studies.reporting.latex) and the report document (studies.reporting.report).

Golden files in tests/golden/ hold the exact expected text for fixed inputs. They change
only by an explicit command: ``python -m tests.regen_golden`` (or ``REGEN_GOLDEN=1 python
-m pytest tests/studies/test_latex.py -k golden``); review the diff before committing it.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from studies.reporting import latex
from solvers.atomic import atomic_path, write_text
from solvers.json_data import jsonable
from studies.reporting.report import render_report, write_summary

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


def check_golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("REGEN_GOLDEN") == "1":
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return
    assert path.is_file(), f"{path} missing: run `python -m tests.regen_golden`"
    expected = path.read_text(encoding="utf-8")
    assert text == expected, f"{name} differs from the golden file; if intended, run `python -m tests.regen_golden`"


# Fixed inputs for the golden files.
STRESS_ROWS = [
    {"link": "ground r1", "paper": 0.42, "ours": 0.5771212215563131, "ok": False},
    {"link": "crank r2", "paper": 0.45, "ours": 0.4504, "ok": True},
    {"link": "rocker r4", "paper": 9.52, "ours": None, "ok": False},
]
STRESS_COLUMNS = {"link": "Link", "paper": "Paper (MPa)", "ours": "Ours (MPa)", "ok": "Reproduced"}

SPECIAL_ROWS = [
    {"quantity": "range error |r - 80| / 80 (%)", "value": 0.3928, "unit": "%", "count": 18},
    {"quantity": "84.00 ± 2.36° & 5.41% of θ₄, F_E #1, $x$, a~b^c {d} \\ e < f > g",
     "value": 84.0039, "unit": "deg", "count": 3},
    {"quantity": "1/2″ × 1″ × 2 mm, 136.40 mm², 10238 mm⁴, −90°, ≤ ≥", "value": 136.4,
     "unit": "mm²", "count": 0},
]
SPECIAL_COLUMNS = [("quantity", "Quantity"), ("value", "Value"), ("unit", "Unit"),
                   ("count", "N (rows)")]


def _value_format(value, row):
    return ".2f" if row["unit"] == "mm²" else ".4f"


def test_golden_table_basic():
    check_golden("table_basic.tex", latex.render_table(
        STRESS_ROWS, STRESS_COLUMNS, "Maximum link stress, load 89.73 N at 82 mm", "tab:basic",
        {"paper": ".2f", "ours": ".3f"}))


def test_golden_table_specials_notes_widths():
    check_golden("table_specials.tex", latex.render_table(
        SPECIAL_ROWS, SPECIAL_COLUMNS, "Specials: 100% of a_b & c # $ ± ° θ₄ |T|", "tab:specials",
        {"value": _value_format}, position="htbp",
        notes=["(a) tolerance +-0.005 deg; 5% of F_E", "(b) r_E <= r4"],
        column_widths={"quantity": "0.45\\linewidth"}))


def test_golden_report():
    records = [
        {"title": "Kinematics & stress (section 5)", "status": "ok",
         "text": ["Load F_E = 89.73 N at 82 mm; 100% recomputed."],
         "tables": [{"path": "tables/kinematics.tex"}],
         "figures": [{"include": "figures/rocker_angle.pdf", "caption": "θ4 over the cycle, ± 2.36°",
                      "label": "fig:rocker_angle", "width": 0.8}],
         "files": [{"path": "figures/mechanism_cycle.gif", "caption": "one crank turn (GIF)"}]},
        {"title": "A failed section", "status": "failed", "error": "ValueError: bad_value 5%",
         "tables": [], "figures": [], "files": []},
    ]
    check_golden("report.tex", render_report(records, title="Reproduction: the paper's results",
                                             preface=["Design: 280 / 104 / 235 / 164 mm."]))


# --- escaping -------------------------------------------------------------------------------

@pytest.mark.parametrize("text, expected", [
    ("5%", r"5\%"), ("a_b", r"a\_b"), ("a&b", r"a\&b"), ("#1", r"\#1"), ("$x$", r"\$x\$"),
    ("{x}", r"\{x\}"), ("~", r"\textasciitilde{}"), ("^", r"\^{}"), ("\\", r"\textbackslash{}"),
    ("|T|", r"\textbar{}T\textbar{}"), ("<", r"\ensuremath{<}"),
    ("±", r"\ensuremath{\pm}"), ("90°", r"90\ensuremath{^\circ}"), ("θ₄", r"\ensuremath{\theta}\ensuremath{_4}"),
    ("×", r"\ensuremath{\times}"), ("mm²", r"mm\ensuremath{^2}"), ("plain text 1.5", "plain text 1.5"),
    ("é", "é"),
])
def test_escape(text, expected):
    assert latex.escape(text) == expected


def test_escaped_cells_and_headers_in_a_table():
    out = latex.render_tabular([{"a": "x_1 & 5% ±"}], {"a": "Value_x (%)"})
    assert r"x\_1 \& 5\% \ensuremath{\pm}" in out
    assert r"Value\_x (\%)" in out
    assert "±" not in out and "x_1" not in out


def test_unknown_symbol_is_an_error_naming_it():
    with pytest.raises(ValueError, match="U\\+2603"):
        latex.escape("snow ☃")
    with pytest.raises(ValueError, match="U\\+2603"):
        latex.render_tabular([{"a": "☃"}], {"a": "A"})


# --- formatting -----------------------------------------------------------------------------

def test_numbers_are_rounded_by_the_column_format():
    out = latex.render_tabular([{"x": 1.23456, "y": 2.0, "n": 7}], {"x": "X", "y": "Y", "n": "N"},
                               {"x": ".2f", "y": ".3e"})
    assert " 1.23 " in out and "2.000e+00" in out and " 7 " in out
    assert "1.2345" not in out


def test_format_cell_special_values():
    assert latex.format_cell(None) == latex.MISSING
    assert latex.format_cell(float("nan"), ".2f") == latex.MISSING
    assert latex.format_cell(True) == "yes" and latex.format_cell(False) == "no"
    assert latex.format_cell(np.float64(0.125), ".2f") == format(0.125, ".2f")
    assert latex.format_cell(np.int64(3)) == "3"
    assert latex.format_cell(math.pi) == format(math.pi, latex.DEFAULT_FLOAT_FORMAT)
    assert latex.format_cell("text", ".2f") == "text"


def test_callable_format_sees_the_row_and_only_numbers():
    seen = []

    def fmt(value, row):
        seen.append((value, row["unit"]))
        return ".0f" if row["unit"] == "rows" else ".3f"

    out = latex.render_tabular([{"v": 18.0, "unit": "rows"}, {"v": 0.39281, "unit": "%"},
                                {"v": "no", "unit": ""}], {"v": "V", "unit": "Unit"}, {"v": fmt})
    assert " 18 " in out and "0.393" in out and " no " in out
    assert seen == [(18.0, "rows"), (0.39281, "%")]


def test_numeric_columns_right_aligned_text_left():
    out = latex.render_tabular([{"a": "x", "b": 1.0, "c": None}, {"a": "y", "b": 2.0, "c": "t"}],
                               {"a": "A", "b": "B", "c": "C"})
    assert out.splitlines()[0] == r"\begin{tabular}{lrl}"


def test_booktabs_rules_caption_label():
    out = latex.render_table(STRESS_ROWS, STRESS_COLUMNS, "Cap", "tab:x")
    for token in (r"\begin{table}", r"\caption{Cap}", r"\label{tab:x}", r"\toprule", r"\midrule",
                  r"\bottomrule", r"\end{table}"):
        assert token in out
    assert r"\hline" not in out
    assert out.index(r"\caption") < out.index(r"\begin{tabular}")


@pytest.mark.parametrize("kwargs, match", [
    ({"label": "tab x"}, "label"),
    ({"float_formats": {"nope": ".2f"}}, "unknown column"),
    ({"column_widths": {"link": "wide"}}, "LaTeX length"),
    ({"column_widths": {"nope": "3cm"}}, "unknown column"),
    ({"notes": "one string"}, "sequence of strings"),
])
def test_bad_table_arguments(kwargs, match):
    args = {"label": "tab:x", **kwargs}
    label = args.pop("label")
    with pytest.raises(ValueError, match=match):
        latex.render_table(STRESS_ROWS, STRESS_COLUMNS, "Cap", label, **args)


def test_missing_column_in_a_row():
    with pytest.raises(ValueError, match=r"rows\[1\]: missing column\(s\) \['ours'\]"):
        latex.render_tabular([{"ours": 1.0}, {}], {"ours": "Ours"})


# --- atomic writes --------------------------------------------------------------------------

def test_write_table_is_atomic_and_overwrites(tmp_path):
    path = tmp_path / "tables" / "t.tex"
    latex.write_table(STRESS_ROWS, STRESS_COLUMNS, path, "First", "tab:t")
    first = path.read_text()
    with pytest.raises(ValueError):
        latex.write_table([{"link": "x"}], STRESS_COLUMNS, path, "Second", "tab:t")
    assert path.read_text() == first  # a failed write leaves the old file whole
    latex.write_table(STRESS_ROWS, STRESS_COLUMNS, path, "Second", "tab:t")
    assert r"\caption{Second}" in path.read_text()
    assert sorted(p.name for p in path.parent.iterdir()) == ["t.tex"]  # no temporary left


def test_atomic_path_removes_the_temporary_on_error(tmp_path):
    target = tmp_path / "f.txt"
    write_text(target, "old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_written_files_have_the_usual_mode(tmp_path):
    path = write_text(tmp_path / "a.txt", "x")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


# --- summary.json ---------------------------------------------------------------------------

def test_summary_is_strict_json(tmp_path):
    import json

    data = {"a": np.float64(1.5), "b": np.arange(3), "c": (1, 2), "d": float("nan"),
            "e": np.bool_(True), "f": Path("x/y"), "g": {"h": np.int32(4)}}
    assert jsonable(data) == {"a": 1.5, "b": [0, 1, 2], "c": [1, 2], "d": None, "e": True,
                              "f": "x/y", "g": {"h": 4}}
    path = write_summary(tmp_path / "summary.json", data)
    assert json.loads(path.read_text())["d"] is None


# --- the fragments are valid LaTeX ------------------------------------------------------------

def test_golden_fragments_compile_with_pdflatex(tmp_path):
    import shutil

    from studies.reporting.report import compile_report, write_report

    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is not on PATH (CI installs texlive-latex-base and "
                    "texlive-latex-recommended; see .ci/run)")
    (tmp_path / "tables").mkdir()
    for name in ("table_basic.tex", "table_specials.tex"):
        shutil.copy(GOLDEN / name, tmp_path / "tables" / name)
    records = [{"title": "Tables", "status": "ok",
                "tables": [{"path": "tables/table_basic.tex"}, {"path": "tables/table_specials.tex"}]}]
    tex = write_report(tmp_path, records, title="Golden fragments")
    status = compile_report(tex)
    assert status.status == "compiled", status.message
    assert (tmp_path / "report.pdf").read_bytes().startswith(b"%PDF")


def test_the_one_csv_writer_neutralises_formula_text_and_keeps_numbers(tmp_path):
    """Every CSV the tool writes (a cohort's patients.csv included) goes through
    studies.reporting.csv_tables: a text cell a spreadsheet would run becomes text."""
    import csv as csv_module

    from studies.reporting.csv_tables import csv_text, write_csv

    rows = [{"id": "=HYPERLINK(\"x\")", "margin": -1.5, "note": "-x", "ok": "plain", "none": None},
            {"id": "@SUM(A1)", "margin": 2, "note": "\tTAB", "ok": "+1", "none": None}]
    cols = ("id", "margin", "note", "ok", "none")
    path = write_csv(tmp_path / "t.csv", rows, cols)
    back = list(csv_module.DictReader(path.open()))
    assert [r["id"] for r in back] == ["'=HYPERLINK(\"x\")", "'@SUM(A1)"]
    assert [r["margin"] for r in back] == ["-1.5", "2"]  # numbers untouched
    assert [r["note"] for r in back] == ["'-x", "'\tTAB"] and [r["ok"] for r in back] == ["plain", "'+1"]
    assert [r["none"] for r in back] == ["", ""]
    assert path.read_text() == csv_text(rows, cols)
