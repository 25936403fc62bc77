"""The error of the simulate stage."""

from __future__ import annotations

from cutpipe.core.errors import CutpipeError

__all__ = ["SimulationError"]


class SimulationError(CutpipeError):
    """A skill cannot be simulated: unreachable, a plate above the start, a diverging loop."""
