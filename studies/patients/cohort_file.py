"""Patients from where a user gives them: the rows of a cohort CSV file (``--cohort``, every
cell checked, errors naming the row and the column), and the NHANES percentile patients
(``--percentiles``)."""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path


from formulation.patient import (ANKLE_RANGE_DEG, HEIGHT_RANGE_M, MASS_RANGE_KG, SEXES, Patient,
                                 PatientError, percentile_table)

from ..validate import UsageError

# The patients are held in memory (about 0.5 kB each, BENCHMARKS.md "Patients"); the
# records and the outputs are streamed
MAX_COHORT_ROWS = 1_000_000

# the Patient fields a refusal may name; cohort CSV column -> Patient field
PATIENT_FIELDS = ("height_m", "mass_kg", "sex", "plantarflexion_deg", "dorsiflexion_deg", "strength_fraction",
                  "arm_torque_nm")
COLUMNS = {"id": None, "sex": "sex", "height_m": "height_m", "mass_kg": "mass_kg",
           "plantar_deg": "plantarflexion_deg", "dorsi_deg": "dorsiflexion_deg",
           "strength_fraction": "strength_fraction"}
REQUIRED_COLUMNS = ("id", "sex", "height_m", "mass_kg")
FIELD_COLUMNS = {f: c for c, f in COLUMNS.items() if f}


def _field_in(message: str) -> str | None:
    for f in sorted(PATIENT_FIELDS, key=len, reverse=True):
        if message.startswith(f"Patient.{f}"):
            return f
    if message.startswith("Patient.plantarflexion_deg + dorsiflexion_deg"):
        return "plantarflexion_deg"
    return None


def make_patient(values: dict, where) -> Patient:
    """``Patient(**values)``; a bad value re-raised as UsageError prefixed by ``where(field)``."""
    try:
        return Patient(**values)
    except PatientError as exc:
        raise UsageError(f"{where(_field_in(str(exc)))}: {exc}") from None


def _cell_number(text: str, where: str, column: str, valid: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{where}, column {column} = {text!r}: expected a number, {valid}") from None
    if not math.isfinite(v):
        raise UsageError(f"{where}, column {column} = {text!r}: expected a finite number, {valid}")
    return v


_VALID = {"height_m": f"in [{HEIGHT_RANGE_M[0]:g}, {HEIGHT_RANGE_M[1]:g}] m",
          "mass_kg": f"in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}] kg",
          "plantar_deg": f"in ({ANKLE_RANGE_DEG[0]:g}, {ANKLE_RANGE_DEG[1]:g}) deg",
          "dorsi_deg": f"in ({ANKLE_RANGE_DEG[0]:g}, {ANKLE_RANGE_DEG[1]:g}) deg",
          "strength_fraction": "in (0, 1]"}


def read_cohort(path, option: str = "--cohort") -> list[tuple[str, Patient]]:
    """(id, Patient) per row of a cohort CSV; UsageError naming the row, column and what is valid."""
    path = Path(path)
    head = f"{option} = {str(path)!r}"
    if path.is_dir():
        raise UsageError(f"{head}: is a directory; expected a CSV file")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise UsageError(f"{head}: not found; expected a CSV file") from None
    except OSError as exc:
        raise UsageError(f"{head}: cannot be read ({exc.strerror or type(exc).__name__}); expected a CSV file") from None
    return parse_cohort(cohort_text(data, head), head)


def cohort_text(data: bytes, head: str) -> str:
    """The text of a cohort file's bytes (UTF-8, a byte-order mark allowed); UsageError
    starting with ``head`` when they are not UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise UsageError(f"{head}: not UTF-8 text; expected a CSV file") from None


class CohortTooLarge(UsageError):
    """A cohort with more rows than its limit (bad input, as any UsageError)."""


def parse_cohort(text: str, head: str, max_rows: int = MAX_COHORT_ROWS) -> list[tuple[str, Patient]]:
    """(id, Patient) per row of the text of a cohort CSV file (:func:`read_cohort`'s rules);
    UsageError starting with ``head`` and naming the row, column and what is valid, and
    CohortTooLarge past ``max_rows`` patients."""
    reader = csv.DictReader(io.StringIO(text))
    header = [h.strip() for h in (reader.fieldnames or [])]
    expected = (f"expected columns {', '.join(REQUIRED_COLUMNS)} and optionally "
                f"{', '.join(c for c in COLUMNS if c not in REQUIRED_COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    unknown = [c for c in header if c not in COLUMNS]
    if missing or unknown:
        what = "; ".join(([f"missing column(s) {', '.join(missing)}"] if missing else [])
                         + ([f"unknown column(s) {', '.join(repr(u) for u in unknown)}"] if unknown else []))
        raise UsageError(f"{head}: {what}; {expected}")
    if len(set(header)) != len(header):
        raise UsageError(f"{head}: a column repeats in the header {header}; {expected}")
    reader.fieldnames = header
    out, seen = [], set()
    for i, row in enumerate(reader, start=2):  # line 1 is the header
        if len(out) >= max_rows:
            raise CohortTooLarge(f"{head}: more than {max_rows} rows; expected at most {max_rows}")
        if None in row:
            raise UsageError(f"{head}: row {i} has {len(header) + len(row[None])} values; expected {len(header)}, "
                             f"one per column")
        if all((v or "").strip() == "" for v in row.values()):
            continue
        where = f"{head}: row {i}"
        pid = (row.get("id") or "").strip()
        if not pid:
            raise UsageError(f"{where}, column id = '': expected a non-empty identifier")
        if pid in seen:
            raise UsageError(f"{where}, column id = {pid!r}: repeats an earlier row; expected unique ids")
        seen.add(pid)
        sex = (row.get("sex") or "").strip().lower()
        if sex not in SEXES:
            raise UsageError(f"{where}, column sex = {row.get('sex')!r}: expected one of {', '.join(SEXES)}")
        values = {"sex": sex}
        for column, fld in COLUMNS.items():
            if fld is None or fld == "sex":
                continue
            cell = (row.get(column) or "").strip()
            if cell == "":
                if column in REQUIRED_COLUMNS:
                    raise UsageError(f"{where}, column {column} = '': expected a number, {_VALID[column]}")
                continue
            values[fld] = _cell_number(cell, where, column, _VALID[column])
        out.append((pid, make_patient(values, lambda f, w=where: f"{w}, column {FIELD_COLUMNS.get(f, f)}")))
    if not out:
        raise UsageError(f"{head}: no patients; expected a header and at least one row")
    return out


def percentile_cohort() -> list[tuple[str, Patient]]:
    """The NHANES percentile patients: the same percentile of height and of mass, per sex."""
    t = percentile_table()
    out = []
    for sex in SEXES:
        for pct in sorted({k[2] for k in t if k[1] == sex}):
            out.append((f"{sex}-p{pct}", Patient(height_m=t[("height_m", sex, pct)].value,
                                                 mass_kg=t[("mass_kg", sex, pct)].value, sex=sex)))
    return out
