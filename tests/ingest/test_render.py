"""The synthetic marker renderer: pose convention, physics, speed."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from cutpipe.core.camera import MarkerSpec
from cutpipe.synth.render import encode_image, marker_visible, render_marker_image
from tests.ingest.reference_render import random_marker_pose, reference_camera

SPEC = MarkerSpec()
H = SPEC.size_m / 2
OBJ = np.array([[-H, H, 0.0], [H, H, 0.0], [H, -H, 0.0], [-H, -H, 0.0]])


def _pose(rx_deg: float, ry_deg: float, rz_deg: float, t: list[float]) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", [180 + rx_deg, ry_deg, rz_deg], degrees=True).as_matrix()
    T[:3, 3] = t
    return T


def _detect_plain(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    det = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250), cv2.aruco.DetectorParameters()
    )
    corners, ids, _ = det.detectMarkers(img)
    assert ids is not None and list(ids.ravel()) == [123]
    return corners[0].reshape(4, 2).astype(np.float64), ids


@pytest.mark.parametrize("rz", [0.0, 35.0, 120.0, -150.0])
def test_render_pose_matches_design_marker_frame_through_plain_opencv(rz: float) -> None:
    cam = reference_camera()
    T = _pose(15.0, -20.0, rz, [0.04, -0.03, 0.6])
    img = render_marker_image(cam, T, SPEC, np.random.default_rng(0))
    corners, _ = _detect_plain(img)
    # detectMarkers order is the order of OBJ: top-left, top-right, bottom-right, bottom-left.
    proj, _ = cv2.projectPoints(OBJ, cv2.Rodrigues(T[:3, :3])[0], T[:3, 3], cam.K, cam.D)
    assert np.max(np.linalg.norm(proj.reshape(4, 2) - corners, axis=1)) < 1.5
    ok, rvec, tvec = cv2.solvePnP(OBJ, corners, cam.K, cam.D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    assert ok
    R = cv2.Rodrigues(rvec)[0]
    angle = np.degrees(np.arccos(np.clip((np.trace(R.T @ T[:3, :3]) - 1) / 2, -1, 1)))
    assert angle < 3.0
    assert np.linalg.norm(tvec.ravel() - T[:3, 3]) < 0.01


def test_render_marker_facing_away_shows_only_background() -> None:
    cam = reference_camera()
    T = _pose(0.0, 180.0, 0.0, [0.0, 0.0, 0.8])  # marker z points away from the camera
    bg = np.full((cam.height, cam.width), 97.0)
    img = render_marker_image(
        cam, T, SPEC, np.random.default_rng(0), background=bg, blur_px=0.0, noise_std=0.0
    )
    assert np.all(img == 97)
    assert not marker_visible(cam, T, SPEC)


def test_render_integrates_pixel_area_on_the_plate() -> None:
    cam = reference_camera()
    T = _pose(0.0, 0.0, 0.0, [0.0, 0.0, 0.7])
    img = render_marker_image(cam, T, SPEC, np.random.default_rng(0), blur_px=0.0, noise_std=0.0)
    # Edge pixels take intermediate values (area coverage), not only black or white.
    vals = np.unique(img[300:420, 580:720])
    assert vals.min() <= 26 and vals.max() >= 224
    assert np.sum((vals > 40) & (vals < 210)) > 20


def test_render_is_deterministic_from_rng() -> None:
    cam = reference_camera()
    T = _pose(10.0, 5.0, 3.0, [0.0, 0.0, 1.0])
    a = render_marker_image(cam, T, SPEC, np.random.default_rng(4))
    b = render_marker_image(cam, T, SPEC, np.random.default_rng(4))
    assert np.array_equal(a, b)


def test_render_gives_a_full_frame() -> None:
    cam = reference_camera()
    rng = np.random.default_rng(1)
    img = render_marker_image(cam, random_marker_pose(cam, SPEC, 1.0, rng), SPEC, rng)
    assert img.shape == (720, 1280) and img.dtype == np.uint8


def test_marker_visible_rejects_behind_oblique_and_outside() -> None:
    cam = reference_camera()
    assert marker_visible(cam, _pose(0, 0, 0, [0.0, 0.0, 1.0]), SPEC)
    assert not marker_visible(cam, _pose(0, 0, 0, [0.0, 0.0, -1.0]), SPEC)
    assert not marker_visible(cam, _pose(80, 0, 0, [0.0, 0.0, 1.0]), SPEC)
    assert not marker_visible(cam, _pose(0, 0, 0, [0.75, 0.0, 1.0]), SPEC)


@pytest.mark.parametrize("fmt", ["jpeg", "png"])
def test_encode_image_round_trips(fmt: str) -> None:
    img = (np.arange(64 * 48) % 251).astype(np.uint8).reshape(48, 64)
    data = encode_image(img, fmt, quality=95)
    back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
    assert back.shape == img.shape
    if fmt == "png":
        assert np.array_equal(back, img)


def test_encode_image_refuses_unknown_format() -> None:
    with pytest.raises(ValueError, match="unsupported format 'bmp'"):
        encode_image(np.zeros((4, 4), np.uint8), "bmp")
