"""The error hierarchy of cutpipe.

Every error a user can cause with bad input is a :class:`CutpipeError`. Its
message is one line that names the file, topic or column and the reason. The
CLI prints it as ``error: <message>`` and exits with code 1; anything else is
a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = [
    "ArtifactError",
    "CalibrationError",
    "ConfigError",
    "CutpipeError",
    "IngestError",
    "OutputError",
    "SchemaVersionError",
]


class CutpipeError(Exception):
    """Base of every error caused by bad input, configuration or artifacts."""


class ConfigError(CutpipeError):
    """The TOML configuration is unreadable or a key has a wrong value."""


class IngestError(CutpipeError):
    """A recording cannot be read: corrupt container, missing topic, bad samples."""


class ArtifactError(CutpipeError):
    """An artifact folder is missing, incomplete, of the wrong kind or corrupt."""


class SchemaVersionError(ArtifactError):
    """An artifact was written with an unknown or newer schema version."""


class CalibrationError(CutpipeError):
    """A calibration session cannot identify what was asked of it."""


class OutputError(CutpipeError):
    """An ``-o``/``--out`` names something cutpipe must not replace (a user's file or folder)."""
