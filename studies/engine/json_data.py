"""Plain JSON data from the values a study computes (numpy scalars and arrays, tuples, NaN,
Paths), for records, summaries and the ``--json`` outputs: one conversion everywhere."""
from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np


def jsonable(value, private: bool = True):
    """Plain JSON data: numpy scalars and arrays to Python, tuples to lists, NaN and inf to
    None (strict JSON has no NaN), Paths to strings. ``private=False`` leaves out the keys
    that start with an underscore (objects kept beside the data for the caller, such as a
    solver's result object), at any depth."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, private) for k, v in value.items() if private or not str(k).startswith("_")}
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        # whole arrays at once (a record may hold columns of 10^4 people)
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return np.where(np.isfinite(value), value, None).tolist()
        return value.tolist()
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_item(v, private) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


_PLAIN = frozenset({str, int, bool, type(None)})


def _item(value, private: bool):
    """:func:`jsonable` of a list's item, the plain Python types without the call."""
    kind = type(value)
    if kind in _PLAIN:
        return value
    if kind is float:
        return value if math.isfinite(value) else None
    return jsonable(value, private)
