"""The few math functions the linkage needs, for numpy arrays and CasADi symbols alike.

Every model equation in :mod:`formulation` is written once against these functions, so the
same code evaluates on numbers (studies, plots, the DE baseline) and on CasADi expressions
(the NLP). Dispatch is on the argument types: any CasADi argument gives a CasADi result.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(*args) -> bool:
    """True when any argument is a CasADi matrix (SX, MX or DM)."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def _unary(np_fn, ca_fn):
    def fn(x):
        # isinstance directly, not is_casadi: these run ~100 times in each fine-grid check
        return ca_fn(x) if isinstance(x, _CASADI_TYPES) else np_fn(x)

    fn.__name__ = np_fn.__name__
    return fn


sqrt = _unary(np.sqrt, ca.sqrt)
sin = _unary(np.sin, ca.sin)
cos = _unary(np.cos, ca.cos)
arccos = _unary(np.arccos, ca.acos)
fabs = _unary(np.abs, ca.fabs)


def arctan2(y, x):
    """Four-quadrant arctangent, radians."""
    return ca.atan2(y, x) if is_casadi(y, x) else np.arctan2(y, x)


def fmax(a, b):
    """Elementwise maximum."""
    return ca.fmax(a, b) if is_casadi(a, b) else np.maximum(a, b)


def fmin(a, b):
    """Elementwise minimum."""
    return ca.fmin(a, b) if is_casadi(a, b) else np.minimum(a, b)


def where(condition, if_true, if_false):
    """Elementwise selection (``numpy.where`` / ``casadi.if_else``)."""
    if is_casadi(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)
