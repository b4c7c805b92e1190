"""jsonable converts whole numpy arrays at once: the same JSON data, value for value and type
for type, as converting them element by element (the reference below)."""
import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from solvers.json_data import jsonable


def element_by_element(value):
    """The reference: every array element and list item converted on its own."""
    if isinstance(value, dict):
        return {str(k): element_by_element(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return element_by_element(value.tolist())
    if isinstance(value, (list, tuple)):
        return [element_by_element(v) for v in value]
    if isinstance(value, np.generic):  # a numpy scalar: its Python value
        value = value.item()
    return None if isinstance(value, float) and not math.isfinite(value) else value


def typed(value):
    """The value with each leaf's type beside it, so that 1 and 1.0 and True differ."""
    if isinstance(value, dict):
        return {k: typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [typed(v) for v in value]
    return (type(value).__name__, value if not (isinstance(value, float) and value == 0) else math.copysign(1, value))


shapes = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)
arrays = st.one_of(
    hnp.arrays(np.float64, shapes, elements=st.floats(allow_nan=True, allow_infinity=True)),
    hnp.arrays(np.float32, shapes, elements=st.floats(width=32, allow_nan=True, allow_infinity=True)),
    hnp.arrays(st.sampled_from([np.int64, np.int8, np.uint16, np.bool_]), shapes))
leaves = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                   st.none(), st.text(max_size=3), arrays)
values = st.recursive(leaves, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(st.text(max_size=3), inner, max_size=3)),
                      max_leaves=12)


@settings(max_examples=300, deadline=None)
@given(values)
def test_whole_arrays_convert_as_element_by_element(value):
    fast = jsonable(value)
    assert typed(fast) == typed(element_by_element(value))
    assert json.loads(json.dumps(fast, allow_nan=False)) == fast


def test_non_finite_entries_of_a_float_array_are_none_and_the_rest_keep_their_sign():
    out = jsonable({"a": np.array([[1.5, np.nan], [-0.0, -np.inf]])})
    assert out == {"a": [[1.5, None], [0.0, None]]}
    assert math.copysign(1, out["a"][1][0]) == -1 and type(out["a"][0][0]) is float
