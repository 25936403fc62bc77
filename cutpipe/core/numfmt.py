"""A figure as text at its unit's precision, for the report page, the CLI and the rerun view."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["DECIMALS", "fmt_value"]

#: Decimals of a figure by its unit: what the measurement resolves, no more.
DECIMALS = {"mm": 2, "deg": 2, "s": 2, "N": 1, "N·m": 2, "%": 1, "": 3}


def fmt_value(v: Any, unit: str = "") -> str:
    """A figure rounded to its unit's precision (:data:`DECIMALS`); ints and text as they are."""
    if v is None:
        return ""
    if isinstance(v, bool) or not isinstance(v, float):
        return str(v)
    if not np.isfinite(v):
        return str(v)
    d = DECIMALS.get(unit, 3)
    if v != 0 and abs(v) < 0.5 * 10.0**-d:  # below the unit's resolution: two significant
        small = f"{v:.2g}"  # digits, but 3 decimals once they show it (0.0062 N: "0.006")
        if abs(v) >= 0.0005 and "e" not in small and len(small.split(".")[-1]) > 3:
            return f"{v:.3f}"
        return small
    text = f"{v:.{d}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text
