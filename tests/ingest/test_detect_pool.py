"""Image decoding and parallel detection over a stream of images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.core.errors import IngestError
from cutpipe.ingest.detect_pool import DetectionRow, detect_jobs
from cutpipe.ingest.images import decode_gray
from cutpipe.synth.render import encode_image, render_marker_image

SPEC = MarkerSpec()
K = np.array([[450.0, 0, 320.0], [0, 450.0, 180.0], [0, 0, 1]])
CAM = CameraModel(K=K, D=np.array([-0.1, 0.03, 0.0, 0.0, 0.0]), width=640, height=360)


def _gray(seed: int = 0, z: float = 0.45) -> np.ndarray:
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[:3, 3] = [0.01 * seed, 0.0, z]
    return render_marker_image(CAM, T, SPEC, np.random.default_rng(seed))


def _raw_job(gray: np.ndarray, fmt: str, pad: int) -> ImageJob:
    h, w = gray.shape
    if fmt == "mono8":
        pix = gray[:, :, None]
    else:
        bgr = cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)
        pix = bgr if fmt == "bgr8" else bgr[:, :, ::-1]
    row = pix.reshape(h, -1)
    padded = np.concatenate([row, np.full((h, pad), 7, np.uint8)], axis=1)
    return ImageJob("cam1", 0, fmt, padded.tobytes(), width=w, height=h, step=row.shape[1] + pad)


@pytest.mark.parametrize("fmt", ["jpeg", "png"])
def test_decode_gray_decodes_compressed_images(fmt: str) -> None:
    gray = _gray()
    out = decode_gray(ImageJob("cam1", 0, fmt, encode_image(gray, fmt, quality=95)))
    assert out is not None and out.shape == gray.shape and out.dtype == np.uint8
    assert np.abs(out.astype(int) - gray).mean() < 2.0


@pytest.mark.parametrize("fmt", ["mono8", "bgr8", "rgb8"])
@pytest.mark.parametrize("pad", [0, 5])
def test_decode_gray_decodes_raw_images_honouring_step(fmt: str, pad: int) -> None:
    gray = _gray()
    out = decode_gray(_raw_job(gray, fmt, pad))
    assert out is not None and out.shape == gray.shape
    assert np.abs(out.astype(int) - gray).max() <= 1


def test_decode_gray_tells_rgb_from_bgr() -> None:
    img = np.zeros((2, 2, 3), np.uint8)
    img[..., 0] = 255  # first channel full
    job = ImageJob("cam1", 0, "bgr8", img.tobytes(), width=2, height=2, step=6)
    as_bgr = decode_gray(job)
    as_rgb = decode_gray(ImageJob("cam1", 0, "rgb8", img.tobytes(), width=2, height=2, step=6))
    assert as_bgr is not None and as_rgb is not None
    assert as_bgr[0, 0] == 29 and as_rgb[0, 0] == 76  # blue weight 0.114, red 0.299


def test_decode_gray_returns_none_for_undecodable_bytes() -> None:
    assert decode_gray(ImageJob("cam1", 0, "jpeg", b"not a jpeg")) is None
    assert decode_gray(ImageJob("cam1", 0, "png", b"")) is None
    assert (
        decode_gray(ImageJob("cam1", 0, "mono8", b"\x00" * 10, width=8, height=8, step=8)) is None
    )


def test_decode_gray_refuses_unsupported_format() -> None:
    with pytest.raises(IngestError, match=r"unsupported image format/encoding '16UC1'.*mono8"):
        decode_gray(ImageJob("cam1", 0, "16UC1", b"\x00" * 8, width=2, height=2, step=4))


def _jobs(n: int) -> list[ImageJob]:
    jobs = []
    for i in range(n):
        if i % 5 == 3:
            jobs.append(ImageJob("cam2", 1000 + i, "jpeg", b"garbage"))
        elif i % 5 == 4:
            blank = np.full((CAM.height, CAM.width), 120, np.uint8)
            jobs.append(ImageJob("cam1", 1000 + i, "png", encode_image(blank, "png")))
        else:
            jobs.append(
                ImageJob(
                    "cam1" if i % 2 else "cam2",
                    1000 + i,
                    "jpeg",
                    encode_image(_gray(i % 3), "jpeg"),
                )
            )
    return jobs


def test_detect_jobs_inline_and_parallel_agree_in_input_order() -> None:
    jobs = _jobs(40)
    cams = {"cam1": CAM, "cam2": CAM}
    done: list[int] = []
    inline = detect_jobs(jobs, cams, SPEC, workers=1)
    par = detect_jobs(iter(jobs), cams, SPEC, workers=2, on_done=done.append)
    assert sum(done) == len(jobs)
    assert [r.t_ns for r in par] == [j.t_ns for j in jobs]
    assert [r.camera for r in par] == [j.camera for j in jobs]
    for a, b in zip(inline, par, strict=True):
        assert isinstance(b, DetectionRow)
        assert a.status == b.status
        np.testing.assert_allclose(a.p_cam_marker, b.p_cam_marker, equal_nan=True)
    statuses = [r.status for r in par]
    assert statuses.count("undecodable") == 8 and statuses.count("no_marker") == 8
    assert statuses.count("ok") == 24
    ok = [r for r in par if r.status == "ok"]
    assert all(r.detected and abs(r.p_cam_marker[2] - 0.45) < 0.002 for r in ok)


def test_detect_jobs_refuses_camera_without_model() -> None:
    with pytest.raises(IngestError, match="camera 'cam9'"):
        detect_jobs(
            _jobs(1)[:1] + [ImageJob("cam9", 5, "jpeg", b"x")], {"cam2": CAM}, SPEC, workers=1
        )


def test_detect_jobs_raises_ingest_error_from_workers() -> None:
    bad = [ImageJob("cam1", 1, "yuv422", b"\x00" * 8, width=2, height=2, step=4)]
    with pytest.raises(IngestError, match="yuv422"):
        detect_jobs(bad, {"cam1": CAM}, SPEC, workers=2)


def test_detect_jobs_tracks_per_camera_within_batches() -> None:
    # Two cameras interleaved, the marker moving: every marker found, same rows
    # inline and in the pool, and the same poses as one image at a time.
    from cutpipe.ingest.aruco import detect_marker

    jobs = []
    for i in range(40):
        z = 0.45 + 0.002 * (i // 2)
        jobs.append(ImageJob(f"cam{1 + i % 2}", i, "png", encode_image(_gray(i // 2, z), "png")))
    cams = {"cam1": CAM, "cam2": CAM}
    inline = detect_jobs(jobs, cams, SPEC, workers=1)
    par = detect_jobs(jobs, cams, SPEC, workers=2)
    assert all(r.status == "ok" for r in inline)
    for j, a, b in zip(jobs, inline, par, strict=True):
        np.testing.assert_array_equal(a.p_cam_marker, b.p_cam_marker)
        gray = decode_gray(j)
        assert gray is not None
        np.testing.assert_array_equal(a.p_cam_marker, detect_marker(gray, CAM, SPEC).p_cam_marker)
