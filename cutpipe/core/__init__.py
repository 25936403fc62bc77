"""The core every stage builds on: errors, frames, configuration, schemas, artifact store.

The names below are imported on first use (PEP 562), so that importing one
light module of the core (``cutpipe.core.errors``) does not load pyarrow.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "Artifact": "artifacts",
    "ArtifactData": "artifacts",
    "InputRef": "artifacts",
    "Store": "artifacts",
    "open_artifact": "artifacts",
    "CAMERAS": "camera",
    "CameraModel": "camera",
    "ImageJob": "camera",
    "MarkerSpec": "camera",
    "Config": "config",
    "load_config": "config",
    "ArtifactError": "errors",
    "CalibrationError": "errors",
    "ConfigError": "errors",
    "CutpipeError": "errors",
    "IngestError": "errors",
    "SchemaVersionError": "errors",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'cutpipe.core' has no attribute {name!r}")
    return getattr(importlib.import_module(f"cutpipe.core.{_HOMES[name]}"), name)
