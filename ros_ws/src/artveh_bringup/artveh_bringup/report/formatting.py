"""Numbers and lists as the report writes them, and values as metrics.json holds them."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["and_list", "cell", "fmt_num", "jsonable"]


def fmt_num(x: float | None, nd: int = 3, unit: str = "") -> str:
    """``x`` to ``nd`` significant digits (``%.2e`` below 1e-3), with its unit; ``n/a`` for None or non-finite."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    s = f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"
    return s + (f" {unit}" if unit else "")


def and_list(xs: Sequence[str]) -> str:
    """``a, b and c``."""
    xs = list(xs)
    if len(xs) <= 1:
        return "".join(xs)
    return ", ".join(xs[:-1]) + " and " + xs[-1]


def cell(v: Any, nd: int = 4) -> str:
    """A table cell: ``-`` for None and non-finite, ``yes``/``no``, integers as such, floats to ``nd`` digits."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            return "-"
        if f == 0.0:
            return "0"
        return f"{f:.{nd}g}" if 1e-3 <= abs(f) < 1e5 else f"{f:.3e}"
    return str(v)


def jsonable(v: Any) -> Any:
    """``v`` with numpy values, tuples and paths made JSON types; non-finite floats as None."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, Path):
        return str(v)
    return v
