"""Decoding of camera images (``CompressedImage`` and raw ``Image``) to gray arrays."""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import ImageJob
from cutpipe.core.errors import IngestError

__all__ = [
    "COMPRESSED_FORMATS",
    "RAW_ENCODINGS",
    "SUPPORTED_FORMATS",
    "decode_gray",
    "decode_gray_checked",
    "decode_rgb",
]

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


#: What libjpeg writes to stderr for damaged data it decodes anyway (jerror.h warnings).
_LIBJPEG_WARNINGS = (b"Corrupt JPEG data", b"Premature end of JPEG file", b"JPEG datastream")
_capture: list[Any] = []


def _imdecode_reporting(buf: NDArray[np.uint8]) -> tuple[NDArray[np.uint8] | None, bool]:
    """``cv2.imdecode`` to gray, and whether libjpeg reported the data corrupt.

    libjpeg decodes damaged data with a warning on stderr (fd 2) and no error
    OpenCV would pass on, so fd 2 is redirected to a file for the call; any
    other output caught meanwhile (a progress bar) is written back.
    """
    if not _capture:
        _capture.append(tempfile.TemporaryFile())
    tmp = _capture[0]
    tmp.seek(0)
    tmp.truncate()
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        os.dup2(tmp.fileno(), 2)
        img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    tmp.seek(0)
    said = tmp.read()
    corrupt = any(w in said for w in _LIBJPEG_WARNINGS)
    if said and not corrupt:
        os.write(2, said)
    return (None if img is None else np.asarray(img, dtype=np.uint8)), corrupt


def is_jpeg(data: bytes | memoryview) -> bool:
    """The bytes start with a JPEG start-of-image marker."""
    return bytes(data[:2]) == b"\xff\xd8"


def decode_gray_checked(job: ImageJob) -> tuple[NDArray[np.uint8] | None, bool]:
    """:func:`decode_gray`, and whether the image is corrupt (a JPEG libjpeg reported).

    A corrupt JPEG also decodes (libjpeg fills in what it could not read); its
    pixels must not be used.
    """
    if _normalise(job.fmt) == "jpeg" and len(job.data) and is_jpeg(job.data):
        return _imdecode_reporting(np.frombuffer(job.data, dtype=np.uint8))
    return decode_gray(job), False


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


def decode_rgb(job: ImageJob) -> NDArray[np.uint8] | None:
    """Decode one image to RGB (gray images are repeated over the three channels).

    Parameters
    ----------
    job : ImageJob
        As in :func:`decode_gray`.

    Returns
    -------
    rgb : array, shape (height, width, 3), uint8, or None
        None when the bytes do not decode.

    Raises
    ------
    IngestError
        For a format or encoding cutpipe does not support.
    """
    fmt = _normalise(job.fmt)
    if fmt in COMPRESSED_FORMATS:
        buf = np.frombuffer(job.data, dtype=np.uint8)
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR) if buf.size else None
        if img is None:
            return None
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), dtype=np.uint8)
    if fmt not in RAW_ENCODINGS:
        raise IngestError(
            f"{job.camera} image at t_ns={job.t_ns}: unsupported image format/encoding "
            f"{job.fmt!r}; supported: {', '.join(SUPPORTED_FORMATS)}"
        )
    channels = RAW_ENCODINGS[fmt]
    w, h = job.width, job.height
    row = w * channels
    step = job.step if job.step > 0 else row
    if w <= 0 or h <= 0 or step < row or len(job.data) < step * h:
        return None
    raw: NDArray[np.uint8] = np.frombuffer(job.data, dtype=np.uint8)
    rows = raw[: step * h].reshape(h, step)[:, :row]
    rgb = np.repeat(rows[:, :, None], 3, axis=2) if channels == 1 else rows.reshape(h, w, 3)
    if fmt == "bgr8":
        rgb = rgb[:, :, ::-1]
    return np.ascontiguousarray(rgb, dtype=np.uint8)
