"""The core every stage builds on: errors, frames, configuration, schemas, artifact store.

The names below are imported on first use, so a process that needs one core
module (a detection worker needs :mod:`cutpipe.core.camera`) imports only it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store, open_artifact
    from cutpipe.core.camera import CAMERAS, CameraModel, ImageJob, MarkerSpec
    from cutpipe.core.config import Config, load_config
    from cutpipe.core.errors import (
        ArtifactError,
        CalibrationError,
        ConfigError,
        CutpipeError,
        IngestError,
        SchemaVersionError,
    )

_WHERE = {
    **dict.fromkeys(
        ("Artifact", "ArtifactData", "InputRef", "Store", "open_artifact"), "artifacts"
    ),
    **dict.fromkeys(("CAMERAS", "CameraModel", "ImageJob", "MarkerSpec"), "camera"),
    **dict.fromkeys(("Config", "load_config"), "config"),
    **dict.fromkeys(
        (
            "ArtifactError",
            "CalibrationError",
            "ConfigError",
            "CutpipeError",
            "IngestError",
            "SchemaVersionError",
        ),
        "errors",
    ),
}

__all__ = [
    "CAMERAS",
    "Artifact",
    "ArtifactData",
    "ArtifactError",
    "CalibrationError",
    "CameraModel",
    "Config",
    "ConfigError",
    "CutpipeError",
    "ImageJob",
    "IngestError",
    "InputRef",
    "MarkerSpec",
    "SchemaVersionError",
    "Store",
    "load_config",
    "open_artifact",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'cutpipe.core' has no attribute {name!r}")
    return getattr(importlib.import_module(f"cutpipe.core.{_WHERE[name]}"), name)
