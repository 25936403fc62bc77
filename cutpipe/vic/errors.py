"""Errors of the variable-impedance (Wu & Billard) part."""

from __future__ import annotations

from cutpipe.core.errors import CutpipeError

__all__ = ["VicError"]


class VicError(CutpipeError):
    """Demos that cannot give a variable-impedance skill: no contact, a phase too short, ..."""
