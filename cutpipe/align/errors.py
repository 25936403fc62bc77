"""Errors of the align stage."""

from __future__ import annotations

from cutpipe.core.errors import CutpipeError

__all__ = ["AlignError"]


class AlignError(CutpipeError):
    """A demo or a set of demos cannot be aligned: too little marker, a gap, bad calibration."""
