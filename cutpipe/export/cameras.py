"""The camera frames of each episode, encoded into the shared video files.

Frame ``k`` of an episode shows the last image its camera took at or before
the frame's time ``t_k`` (the first image for frames before it): what a
policy running at ``fps`` would have seen. A demo whose recording lacks a
camera another demo has gets black frames for it — LeRobot's features are
dataset-wide, every episode has every video feature — and the sidecar says
so. Frames are padded with black to even width and height (yuv420p); the
padding is at the right and bottom, so pixel coordinates (and intrinsics)
stay valid.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Generator, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.export.errors import ExportError
from cutpipe.export.layout import VIDEO_FILES_SIZE_IN_MB, VIDEO_PATH
from cutpipe.export.params import ExportParams
from cutpipe.export.sources import CameraImages
from cutpipe.export.stats import pixel_histogram, sample_frame_indices
from cutpipe.export.video import VideoFile, encoder_for
from cutpipe.ingest.images import decode_rgb

__all__ = ["CameraWriter", "camera_sizes", "frame_indices", "video_key"]

#: Images decoded ahead of the encoder (a few frames: bounded memory).
PREFETCH = 4


def video_key(camera: str) -> str:
    return f"observation.images.{camera}"


def frame_indices(image_t_ns: NDArray[np.int64], t_ns: NDArray[np.int64]) -> NDArray[np.int64]:
    """For each frame time, the last image at or before it (the first image before that)."""
    return np.clip(np.searchsorted(image_t_ns, t_ns, side="right") - 1, 0, None).astype(np.int64)


def camera_sizes(recordings: Sequence[Artifact | None], topics: Sequence[Mapping[str, str]]
                 ) -> dict[str, tuple[int, int]]:  # fmt: skip
    """``(height, width)`` of each camera some demo has, from the recordings' camera_info.

    Raises
    ------
    ExportError
        A camera of two sizes across the demos (a video feature has one shape).
    """
    sizes: dict[str, dict[tuple[int, int], str]] = {}
    for rec, tops in zip(recordings, topics, strict=True):
        if rec is None or not rec.has_table("camera_info"):
            continue
        info = rec.table("camera_info").to_pylist()
        for row in info:
            if row["camera"] in tops:
                sizes.setdefault(row["camera"], {})[(row["height"], row["width"])] = str(rec.path)
    for cam, found in sizes.items():
        if len(found) > 1:
            listed = "; ".join(f"{w}x{h} in {p}" for (h, w), p in found.items())
            raise ExportError(f"{cam} has images of different sizes across the demos: {listed}")
    return {cam: next(iter(found)) for cam, found in sorted(sizes.items())}


@dataclass
class _Open:
    file: VideoFile
    chunk: int
    index: int


class CameraWriter:
    """The video files of one camera: frames of episode after episode, files rolled over
    at LeRobot's ``video_files_size_in_mb``.

    Parameters
    ----------
    root : Path
        The dataset folder being written.
    camera : str
    size : (height, width) of the camera's images
    params : ExportParams
    """

    def __init__(self, root: Path, camera: str, size: tuple[int, int], params: ExportParams):
        self.root, self.camera, self.params = root, camera, params
        self.height, self.width = size
        self.encoder = encoder_for(params.codec)
        self.shape = (self.height + self.height % 2, self.width + self.width % 2, 3)
        self.histograms: list[NDArray[np.int64]] = []
        self.sampled: list[int] = []
        self.files: list[Path] = []
        self._open: _Open | None = None
        self._next = (0, 0)

    def _file(self) -> _Open:
        full = self._open is not None and self._open.file.bytes >= VIDEO_FILES_SIZE_IN_MB * 2**20
        if self._open is None or full:
            if self._open is not None:
                self._open.file.close()
            chunk, index = self._next
            path = self.root / VIDEO_PATH.format(
                video_key=video_key(self.camera), chunk_index=chunk, file_index=index
            )
            p = self.params
            h, w, _ = self.shape
            self._open = _Open(VideoFile(path, p.fps, w, h, p.codec, p.crf, p.gop), chunk, index)
            self.files.append(path)
            self._next = (chunk, index + 1)
        return self._open

    def _pad(self, img: NDArray[np.uint8], where: str) -> NDArray[np.uint8]:
        if img.shape[:2] != (self.height, self.width):
            raise ExportError(
                f"{where}: image of {img.shape[1]}x{img.shape[0]} px, its camera_info says "
                f"{self.width}x{self.height}"
            )
        if img.shape == self.shape:
            return img
        out = np.zeros(self.shape, dtype=np.uint8)
        out[: self.height, : self.width] = img
        return out

    def _frames(
        self,
        images: CameraImages,
        idx: NDArray[np.int64],
        black: NDArray[np.uint8],
        where: str,
        report: dict[str, Any],
    ) -> Generator[NDArray[np.uint8]]:
        """The frames of ``idx`` (non-decreasing image indices), a few images decoded ahead
        in a thread (OpenCV releases the GIL) while the encoder works; an image that does
        not decode holds the previous frame."""
        uniq, repeats = np.unique(idx, return_counts=True)
        report["undecodable"] = 0
        last = black
        with ThreadPoolExecutor(max_workers=1) as pool:
            ahead: deque[Future[NDArray[np.uint8] | None]] = deque()
            todo = iter(uniq.tolist())
            for i in islice(todo, PREFETCH):
                ahead.append(pool.submit(decode_rgb, images.jobs[i]))
            for n in repeats.tolist():
                img = ahead.popleft().result()
                nxt = next(todo, None)
                if nxt is not None:
                    ahead.append(pool.submit(decode_rgb, images.jobs[nxt]))
                if img is None:
                    report["undecodable"] += 1
                else:
                    last = self._pad(img, where)
                for _ in range(n):
                    yield last

    def add_episode(
        self, t_ns: NDArray[np.int64], images: CameraImages | None, where: str
    ) -> dict[str, Any]:
        """Encode the frames of one episode; its LeRobot video columns and a report.

        Parameters
        ----------
        t_ns : array, shape (n,), int64 ns — the episode's frame times
        images : the camera's images in the demo's recording, or None (black frames)
        where : the demo, for messages
        """
        f = self._file()
        start = f.file.seconds
        sample = set(sample_frame_indices(len(t_ns)).tolist())
        hist = np.zeros((3, 256), dtype=np.int64)
        report: dict[str, Any] = {"source": "recorded" if images else "missing: black frames"}
        black = np.zeros(self.shape, dtype=np.uint8)
        frames: Generator[NDArray[np.uint8]] | None = None
        if images is not None:
            idx = frame_indices(images.t_ns, t_ns)
            age = (t_ns - images.t_ns[idx]) * 1e-9
            report.update(
                images=len(images.jobs),
                frames_before_first_image=int(np.sum(t_ns < images.t_ns[0])),
                max_image_age_s=float(age[age >= 0].max()) if np.any(age >= 0) else 0.0,
            )
            frames = self._frames(images, idx, black, where, report)
        for k in range(len(t_ns)):
            frame = black if frames is None else next(frames)
            f.file.write(frame)
            if k in sample:
                hist += pixel_histogram(frame)
        if frames is not None:
            frames.close()  # ends its decoding thread
        self.histograms.append(hist)
        self.sampled.append(len(sample))
        key = video_key(self.camera)
        columns = {
            f"videos/{key}/chunk_index": f.chunk,
            f"videos/{key}/file_index": f.index,
            f"videos/{key}/from_timestamp": start,
            f"videos/{key}/to_timestamp": f.file.seconds,
        }
        return {"columns": columns, "report": report}

    def close(self) -> None:
        if self._open is not None:
            self._open.file.close()
            self._open = None
