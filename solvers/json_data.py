"""Plain JSON data from what the solvers and studies compute (numpy scalars and arrays,
tuples, dataclasses, NaN, Paths), for a result's ``to_dict``, records, summaries and the
``--json`` outputs: one conversion everywhere."""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from pathlib import Path

import numpy as np

#: a dataclass field's metadata key: the field holds constraint rows on the solver's grid, most
#: of a result's size, left out by :func:`jsonable` with ``rows=False`` (a result's ``to_dict``
#: unless asked for them)
SOLVER_ROWS = "solver_rows"
_PLAIN = frozenset({str, int, bool, type(None)})


def jsonable(value, private: bool = True, rows: bool = True):
    """Plain JSON data: numpy scalars and arrays to Python, tuples to lists, a dataclass to
    the dict of its fields, NaN and inf to None (strict JSON has no NaN), Paths to strings.
    ``private=False`` leaves out the keys that start with an underscore (objects kept beside
    the data for the caller, such as a solver's result object), ``rows=False`` the fields
    marked :data:`SOLVER_ROWS`, each at any depth. One pass, no copy of what it leaves out."""
    kind = type(value)
    if kind is float:  # first: most of the numbers
        return value if math.isfinite(value) else None
    if kind in _PLAIN:
        return value
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, private, rows) for k, v in value.items() if private or not str(k).startswith("_")}
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        # whole arrays at once (a record may hold columns of 10^4 people)
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return np.where(np.isfinite(value), value, None).tolist()
        return value.tolist()
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v, private, rows) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name), private, rows) for f in fields(value)
                if (rows or not f.metadata.get(SOLVER_ROWS)) and (private or not f.name.startswith("_"))}
    return value
