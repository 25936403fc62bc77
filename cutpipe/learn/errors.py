"""Errors of the fit stage."""

from __future__ import annotations

from cutpipe.core.errors import CutpipeError

__all__ = ["FitError"]


class FitError(CutpipeError):
    """An aligned set cannot be fitted: NaNs, too few samples, inconsistent demos."""
