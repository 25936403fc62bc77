"""Names of the simulation's figures: light (no numerics), for summaries and the CLI."""

from __future__ import annotations

__all__ = ["AXES"]

#: The wrench axes of Table 2, in column order.
AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
