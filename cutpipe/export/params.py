"""The parameters of ``cutpipe export lerobot``, validated into a frozen dataclass."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from cutpipe.export.errors import ExportError

__all__ = ["CODECS", "DEFAULT_TASK", "ExportParams"]

#: ``--codec`` values.
CODECS = ("h264", "av1")
DEFAULT_TASK = "cut soft tissue with the sensorised knife"


@dataclass(frozen=True)
class ExportParams:
    """How the demos become a LeRobot dataset.

    Attributes
    ----------
    fps : int
        Frame rate of the dataset, Hz (LeRobot's ``fps`` is an integer); the
        demos are resampled to it.
    task : str
        The natural-language task of every episode (``meta/tasks.parquet``).
    videos : bool
        Encode the camera images as ``observation.images.cam1`` / ``cam2`` videos.
    codec : str
        ``h264`` (libx264) or ``av1`` (SVT-AV1), as LeRobot's encoders.
    crf : int
        Constant rate factor of the encoder (LeRobot's default 30).
    gop : int
        Keyframe interval, frames (LeRobot's default 2: fast random access).
    robot_type : str
        ``info.json``'s ``robot_type``.
    """

    fps: int = 50
    task: str = DEFAULT_TASK
    videos: bool = True
    codec: str = "h264"
    crf: int = 30
    gop: int = 2
    robot_type: str = "cutpipe_sensorised_knife"

    def __post_init__(self) -> None:
        if not 1 <= self.fps <= 1000:
            raise ExportError(f"--fps {self.fps}: expected an integer from 1 to 1000 Hz")
        if self.codec not in CODECS:
            raise ExportError(f"--codec {self.codec!r}: expected one of {', '.join(CODECS)}")
        if not self.task.strip():
            raise ExportError("--task: the task text is empty")
        if not 0 <= self.crf <= 63 or self.gop < 1:
            raise ExportError(f"crf {self.crf} / gop {self.gop}: expected 0..63 and >= 1")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)
