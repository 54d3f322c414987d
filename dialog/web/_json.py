"""Strict JSON: what the service and ``study report --json`` print is JSON any reader accepts.

Python's :func:`json.dumps` writes ``Infinity`` and ``NaN`` for non-finite floats (an odds ratio
of a table with an empty cell, a mean of nothing), which is not JSON: browsers' ``JSON.parse``
and most other readers refuse it. :func:`finite` replaces every non-finite float by ``None``
(``null``), and :func:`dumps` writes with ``allow_nan=False`` after it, so a value that slips
through is an error here rather than a broken document elsewhere.

>>> dumps({"odds": float("inf"), "p": 0.5, "xs": [float("nan"), 1]})
'{"odds": null, "p": 0.5, "xs": [null, 1]}'
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["dumps", "finite"]


def finite(value: Any) -> Any:
    """``value`` with every non-finite float (``inf``, ``-inf``, ``nan``) replaced by ``None``.

    Dicts (any mapping), lists and tuples are copied as dicts and lists; other values are returned
    as they are.

    >>> finite([1.5, float("-inf"), {"a": (float("nan"),)}])
    [1.5, None, {'a': [None]}]
    """
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(item) for item in value]
    return value


def dumps(value: Any, **options: Any) -> str:
    """``json.dumps`` of :func:`finite` ``(value)`` with ``allow_nan=False`` (other options passed on).

    Raises:
        TypeError: for a value that is not JSON data.
    """
    return json.dumps(finite(value), allow_nan=False, **options)
