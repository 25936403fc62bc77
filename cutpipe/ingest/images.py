"""Decoding of camera images (``CompressedImage`` and raw ``Image``) to gray arrays."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import ImageJob
from cutpipe.core.errors import IngestError

__all__ = ["COMPRESSED_FORMATS", "RAW_ENCODINGS", "SUPPORTED_FORMATS", "decode_gray", "decode_rgb"]

#: ``CompressedImage.format`` values (after normalisation, see :func:`_normalise`).
COMPRESSED_FORMATS: tuple[str, ...] = ("jpeg", "png")
#: ``Image.encoding`` values, with their channel count.
RAW_ENCODINGS: dict[str, int] = {"mono8": 1, "bgr8": 3, "rgb8": 3}
SUPPORTED_FORMATS: tuple[str, ...] = COMPRESSED_FORMATS + tuple(RAW_ENCODINGS)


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
