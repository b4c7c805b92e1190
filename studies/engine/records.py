"""A case's record on disk: where it lives, reading it back, whether a rerun may reuse it,
what of it is comparable between runs, writing it, and naming the cases that raised."""
from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from solvers.atomic import write_text
from .provenance import versions
from solvers.json_data import jsonable

RECORDS_DIR = "records"


#: Record fields that differ between two runs of the same case (top level and in the
#: result): not part of what the case found.
VOLATILE_FIELDS = ("wall_time_s", "versions", "worker")


def record_path(out_dir: Path, case) -> Path:
    return Path(out_dir) / RECORDS_DIR / f"{case.name}.json"


def load_record(path: Path) -> dict | None:
    """A record, or None when it is missing, cut off or not a record."""
    try:
        record = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def is_finished(record: dict | None, case, settings: str, code: str) -> bool:
    """Whether ``record`` is this very case's (its name and every field of it), finished,
    with these settings and this code."""
    return (bool(record) and record.get("status") == "ok" and record.get("name") == case.name
            and record.get("case") == json.loads(json.dumps(jsonable(dataclasses.asdict(case))))
            and record.get("settings_key") == settings and record.get("code_version") == code)


def _volatile(key: str) -> bool:
    return key in VOLATILE_FIELDS or key.endswith("_time_s")


def comparable(record: dict) -> dict:
    """The record without the fields that differ between runs of the same case: its times
    (every ``*_time_s`` at any depth: the record's, the result's, a presolve's inside the
    result's extra), the versions and the worker's process id."""
    if isinstance(record, dict):
        return {k: comparable(v) for k, v in record.items() if not _volatile(k)}
    if isinstance(record, list):
        return [comparable(v) for v in record]
    return record


def complete_record(partial: dict, study: str, config, settings: str, code: str) -> dict:
    return {"study": study, **partial, "settings_key": settings, "code_version": code,
            "config": dataclasses.asdict(config), "versions": versions()}


def write_record(out_dir: Path | None, case, record: dict) -> dict:
    """Write the record (not when ``out_dir`` is None); returns it as a rerun will read it
    back (JSON types: lists, None for a non-finite number), so fresh and reused records
    compare equal."""
    text = json.dumps(jsonable(record), indent=1, allow_nan=False)
    if out_dir is not None:
        write_text(record_path(out_dir, case), text + "\n")
    return json.loads(text)


def iter_records(out_dir, cases: Sequence):
    """The records of ``cases`` read back from ``out_dir`` one at a time, in the given
    order (a missing or unreadable record gives None)."""
    for case in cases:
        yield load_record(record_path(out_dir, case))


def errors(records: Sequence[dict]) -> list[str]:
    """Names of the cases whose ``solve_case`` raised."""
    return [r["name"] for r in records if r.get("status") != "ok"]


def _shown(names: Sequence[str]) -> str:
    return ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def report_errors(command: str, names: Sequence[str], out_dir) -> int:
    """One line on stderr naming the cases that raised (at most five) and where their
    tracebacks are; the exit code (1 when any raised, else 0)."""
    if not names:
        return 0
    print(f"ankle-design {command}: error: {len(names)} case{'' if len(names) == 1 else 's'} raised "
          f"({_shown(names)}); tracebacks in {Path(out_dir) / RECORDS_DIR}/", file=sys.stderr)
    return 1


def report_failures(command: str, what: str, names: Sequence[str], where) -> int:
    """One line on stderr: the study ran, but ``names`` (at most five shown) are ``what``
    (``"rows without a verified design"``), details in ``where``; the exit code (1 when
    any, else 0)."""
    if not names:
        return 0
    print(f"ankle-design {command}: error: {what}: {len(names)} ({_shown(names)}); see {where}", file=sys.stderr)
    return 1
