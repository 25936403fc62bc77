"""The core every stage builds on: errors, frames, configuration, schemas, artifact store."""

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
