"""Camera frames to MP4 with PyAV, the way LeRobot's own encoder writes them.

As LeRobot's ``encode_video_frames``: ``yuv420p``, GOP 2 (a keyframe every
other frame, for fast random access), CRF 30, the stream's time base
``1/fps`` and frame ``i`` at ``pts = i`` — so a frame's timestamp in the file
is exactly ``i / fps``, which is what LeRobot's decoder looks up
(``from_timestamp + timestamp``, tolerance 1e-4 s). The episodes of one file
follow each other: the pts go on counting across episodes.

``h264`` is libx264, ``av1`` SVT-AV1 (LeRobot's default codec), when the
PyAV wheel has them (its wheels bundle both); the first available of a few
fallbacks otherwise. Encoding is deterministic (same frames, same bytes);
the MP4 muxer writes no creation time when none is given, so a re-export is
byte-identical (see docs/export.md).
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import av
import numpy as np
from numpy.typing import NDArray

from cutpipe.export.errors import ExportError

__all__ = ["ENCODERS", "VideoFile", "encoder_for", "video_info"]

#: Encoder names per ``--codec``, in order of preference.
ENCODERS: dict[str, tuple[str, ...]] = {
    "h264": ("libx264", "libopenh264", "h264"),
    "av1": ("libsvtav1", "libaom-av1", "librav1e", "av1"),
}
PIX_FMT = "yuv420p"


def encoder_for(codec: str) -> str:
    """The first encoder of ``codec`` that this PyAV build has."""
    for name in ENCODERS[codec]:
        try:
            av.Codec(name, "w")
        except (av.codec.codec.UnknownCodecError, ValueError):
            continue
        return name
    raise ExportError(
        f"--codec {codec}: this PyAV build has none of the encoders {', '.join(ENCODERS[codec])}"
    )


def _options(encoder: str, crf: int, gop: int) -> dict[str, str]:
    opts = {"g": str(gop), "crf": str(crf)}
    if encoder == "libsvtav1":
        opts["preset"] = "12"  # LeRobot's LIBSVTAV1_DEFAULT_PRESET
    return opts


class VideoFile:
    """One MP4 file being written; frames of consecutive episodes appended in order.

    Parameters
    ----------
    path : Path
    fps : int
    width, height : int
        Even (yuv420p halves the chroma planes).
    codec : str
        ``h264`` or ``av1``.
    crf, gop : int
    """

    def __init__(
        self, path: Path, fps: int, width: int, height: int, codec: str, crf: int, gop: int
    ) -> None:
        self.path = path
        self.encoder = encoder_for(codec)
        os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1: errors only, not its banner
        path.parent.mkdir(parents=True, exist_ok=True)
        self._container: Any = av.open(str(path), mode="w", format="mp4")
        stream: Any = self._container.add_stream(
            self.encoder, rate=fps, options=_options(self.encoder, crf, gop)
        )
        stream.width, stream.height, stream.pix_fmt = width, height, PIX_FMT
        stream.time_base = Fraction(1, fps)
        self._stream = stream
        self._fps = fps
        self.frames = 0
        self.bytes = 0

    @property
    def seconds(self) -> float:
        """Duration written so far, s (frames / fps)."""
        return self.frames / self._fps

    def write(self, frame_rgb: NDArray[np.uint8]) -> None:
        """Append one frame, shape (height, width, 3), uint8 RGB."""
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame_rgb), format="rgb24")
        frame.pts = self.frames
        frame.time_base = Fraction(1, self._fps)
        self._mux(self._stream.encode(frame))
        self.frames += 1

    def _mux(self, packets: Any) -> None:
        for p in packets:
            self.bytes += p.size
            self._container.mux(p)

    def close(self) -> None:
        """Flush the encoder and finish the file."""
        self._mux(self._stream.encode(None))
        self._container.close()


def video_info(path: Path, gop: int, crf: int) -> dict[str, Any]:
    """A video feature's ``info`` block, probed from the file as LeRobot's ``get_video_info``."""
    with av.open(str(path)) as c:
        s: Any = c.streams.video[0]
        return {
            "video.height": int(s.height),
            "video.width": int(s.width),
            "video.codec": str(s.codec_context.codec.canonical_name),
            "video.pix_fmt": str(s.pix_fmt),
            "video.is_depth_map": False,
            "video.fps": int(s.base_rate),
            "video.channels": 3,
            "video.g": gop,
            "video.crf": crf,
            "has_audio": len(c.streams.audio) > 0,
        }
