"""Errors of the export stage."""

from __future__ import annotations

from cutpipe.core.errors import CutpipeError

__all__ = ["ExportError"]


class ExportError(CutpipeError):
    """Demos cannot be exported: a missing recording, an unusable --out, a too-short demo."""
