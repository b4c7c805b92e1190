"""Tables as :class:`pandas.DataFrame`: pandas is the optional extra ``frames``, asked for
only when a table is converted, so everything else in the API works without it."""
from __future__ import annotations

from typing import Sequence


def require_pandas():
    """The pandas module, or an ImportError that names the extra which installs it."""
    try:
        import pandas
    except ImportError:  # pragma: no cover - the frames extra is in the test extra
        raise ImportError("to_frame() needs pandas: pip install 'ankle-rehab-design[frames]'") from None
    return pandas


def frame(rows: Sequence[dict]):
    """A :class:`pandas.DataFrame` of ``rows`` (dicts; a result's ``to_dict()`` works).

    >>> float(frame([{"a_mm": 1.0}, {"a_mm": 2.0}])["a_mm"].sum())
    3.0
    """
    return require_pandas().DataFrame([dict(r) for r in rows])
