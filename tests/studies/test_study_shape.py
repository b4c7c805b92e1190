"""Every study has the one shape of docs/ARCHITECTURE.md: its ``aggregate`` takes the engine's
records of its cases and the study's config, and nothing else."""
from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import studies

ROOT = Path(studies.__file__).resolve().parent


def _modules_defining_aggregate() -> list[str]:
    """The modules under studies/ whose source defines a top-level ``aggregate``."""
    names = []
    for path in sorted(ROOT.rglob("*.py")):
        if "\ndef aggregate(" in path.read_text(encoding="utf-8"):
            parts = path.relative_to(ROOT.parent).with_suffix("").parts
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_every_study_aggregates_its_records_and_its_config_alone():
    modules = _modules_defining_aggregate()
    # the eight studies that aggregate: a scan that found none would pass vacuously
    assert {"studies.compare.summary", "studies.robustness.summary", "studies.classical.outputs",
            "studies.tolerance", "studies.patients.cohort", "studies.patients.device",
            "studies.accommodation.study", "studies.paper.job"} <= set(modules), modules
    shapes = {}
    for name in modules:
        params = inspect.signature(importlib.import_module(name).aggregate).parameters.values()
        shapes[name] = [(p.name, p.kind, p.default is inspect.Parameter.empty) for p in params]
    wrong = {name: shape for name, shape in shapes.items()
             if len(shape) != 2 or shape[0][0] != "records"
             or any(kind is not inspect.Parameter.POSITIONAL_OR_KEYWORD or not required
                    for _, kind, required in shape)}
    assert not wrong, wrong
