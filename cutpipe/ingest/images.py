"""Decoding of camera images (``CompressedImage`` and raw ``Image``) to gray arrays."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import ImageJob
from cutpipe.core.errors import IngestError

__all__ = ["COMPRESSED_FORMATS", "RAW_ENCODINGS", "SUPPORTED_FORMATS", "decode_gray"]

#: ``CompressedImage.format`` values (after normalisation, see :func:`_normalise`).
COMPRESSED_FORMATS: tuple[str, ...] = ("jpeg", "png")
#: ``Image.encoding`` values, with their channel count.
RAW_ENCODINGS: dict[str, int] = {"mono8": 1, "bgr8": 3, "rgb8": 3}
SUPPORTED_FORMATS: tuple[str, ...] = COMPRESSED_FORMATS + tuple(RAW_ENCODINGS)


@contextmanager
def _quiet_stderr_fd() -> Iterator[None]:
    """Send file descriptor 2 to /dev/null for the duration (C libraries' warnings).

    libjpeg reports a corrupt or truncated image on stderr before OpenCV returns
    None; cutpipe counts such frames (``undecodable``) and says so in one line,
    so the C library's own lines would only precede the summary as noise.
    """
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def _normalise(fmt: str) -> str:
    """``jpeg`` for ``jpg`` / ``JPEG`` / ``mono8; jpeg compressed bgr8`` etc., else lower-cased."""
    f = fmt.strip().lower()
    if f in RAW_ENCODINGS:
        return f
    if "jpeg" in f or "jpg" in f:
        return "jpeg"
    if "png" in f:
        return "png"
    return f


def decode_gray(job: ImageJob) -> NDArray[np.uint8] | None:
    """Decode one image to gray.

    Parameters
    ----------
    job : ImageJob
        ``fmt`` is a ``CompressedImage.format`` (jpeg or png, e.g. ``"jpeg"``,
        ``"png"``, ``"bgr8; jpeg compressed bgr8"``) or a raw ``Image.encoding``
        (``mono8``, ``bgr8``, ``rgb8``, with ``width``, ``height`` and ``step``
        in bytes per row, which may include padding).

    Returns
    -------
    gray : array, shape (height, width), uint8, or None
        None when the bytes do not decode (corrupt or truncated data); the
        caller counts those frames.

    Raises
    ------
    IngestError
        For a format or encoding cutpipe does not support.
    """
    fmt = _normalise(job.fmt)
    if fmt in COMPRESSED_FORMATS:
        buf = np.frombuffer(job.data, dtype=np.uint8)
        if buf.size == 0:
            return None
        with _quiet_stderr_fd():  # libjpeg prints "Corrupt JPEG data: ..." from C
            img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
        return None if img is None else np.asarray(img, dtype=np.uint8)
    if fmt in RAW_ENCODINGS:
        return _decode_raw(job, RAW_ENCODINGS[fmt], fmt)
    raise IngestError(
        f"{job.camera} image at t_ns={job.t_ns}: unsupported image format/encoding "
        f"{job.fmt!r}; supported: {', '.join(SUPPORTED_FORMATS)}"
    )


def _decode_raw(job: ImageJob, channels: int, fmt: str) -> NDArray[np.uint8] | None:
    w, h = job.width, job.height
    row = w * channels
    step = job.step if job.step > 0 else row
    if w <= 0 or h <= 0 or step < row or len(job.data) < step * (h - 1) + row:
        return None
    buf = np.frombuffer(job.data, dtype=np.uint8)
    if len(buf) < step * h:
        buf = np.concatenate([buf, np.zeros(step * h - len(buf), dtype=np.uint8)])
    rows = buf[: step * h].reshape(h, step)[:, :row]
    if channels == 1:
        return np.ascontiguousarray(rows)
    img = np.ascontiguousarray(rows.reshape(h, w, 3))
    code = cv2.COLOR_BGR2GRAY if fmt == "bgr8" else cv2.COLOR_RGB2GRAY
    return np.asarray(cv2.cvtColor(img, code), dtype=np.uint8)
