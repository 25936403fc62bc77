"""Accurate marker detection, checked on two independently built renderers."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from cutpipe.core.camera import MarkerSpec, marker_corners
from cutpipe.core.frames import matrix_from_quat
from cutpipe.ingest import aruco
from cutpipe.ingest.aruco import MarkerObservation, detect_marker
from cutpipe.synth.render import render_marker_image
from tests.ingest.reference_render import random_marker_pose, reference_camera, render_reference

SPEC = MarkerSpec()
CAM = reference_camera()


def _render(which: str, T: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    blur = rng.uniform(0.3, 1.2)
    margin = rng.uniform(0.6, 1.5)
    if which == "reference":
        return render_reference(
            CAM, T, SPEC, rng, blur_px=blur, margin_cells=margin, gain=rng.uniform(0.8, 1.1)
        )
    img = render_marker_image(
        CAM,
        T,
        SPEC,
        rng,
        blur_px=blur,
        margin_cells=margin,
        gain=rng.uniform(0.7, 1.2),
        noise_std=rng.uniform(1.0, 3.0),
    )
    q = int(rng.integers(70, 96))
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, q])
    return cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)


def _errors(which: str, distance: float, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    pos, ang = [], []
    for _ in range(n):
        T = random_marker_pose(CAM, SPEC, distance, rng)
        obs = detect_marker(_render(which, T, rng), CAM, SPEC)
        assert obs.detected and obs.status == "ok"
        pos.append(1000 * np.linalg.norm(obs.p_cam_marker - T[:3, 3]))
        R = matrix_from_quat(obs.quat_wxyz)
        ang.append(np.degrees(np.arccos(np.clip((np.trace(R.T @ T[:3, :3]) - 1) / 2, -1, 1))))
    return np.array(pos), np.array(ang)


@pytest.mark.parametrize("which", ["cutpipe", "reference"])
def test_detect_marker_is_submillimetre_at_1m_on_both_renderers(which: str) -> None:
    pos_mm, ang_deg = _errors(which, 1.0, 20, seed=11)
    assert np.median(pos_mm) <= 0.6
    assert np.median(ang_deg) <= 0.3


@pytest.mark.parametrize("which", ["cutpipe", "reference"])
@pytest.mark.parametrize(("distance", "max_median_mm"), [(0.5, 0.25), (1.5, 3.0)])
def test_detect_marker_accuracy_near_and_far(
    which: str, distance: float, max_median_mm: float
) -> None:
    pos_mm, ang_deg = _errors(which, distance, 10, seed=int(distance * 10))
    assert np.median(pos_mm) <= max_median_mm
    assert np.median(ang_deg) <= 0.5


def test_detect_marker_corners_in_detectmarkers_order_and_design_frame() -> None:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", [200, 10, 70], degrees=True).as_matrix()
    T[:3, 3] = [0.05, 0.02, 0.7]
    img = render_marker_image(CAM, T, SPEC, np.random.default_rng(3))
    obs = detect_marker(img, CAM, SPEC)
    proj, _ = cv2.projectPoints(
        marker_corners(SPEC.size_m), cv2.Rodrigues(T[:3, :3])[0], T[:3, 3], CAM.K, CAM.D
    )
    assert np.max(np.linalg.norm(obs.corners_px - proj.reshape(4, 2), axis=1)) < 0.1
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250))
    plain, _, _ = det.detectMarkers(img)
    assert np.max(np.linalg.norm(obs.corners_px - plain[0].reshape(4, 2), axis=1)) < 2.0
    # Marker x axis right, y up in the print, z towards the camera: the docs/contract.md frame.
    assert np.allclose(matrix_from_quat(obs.quat_wxyz), T[:3, :3], atol=5e-3)
    assert np.allclose(obs.p_cam_marker, T[:3, 3], atol=1e-3)
    assert obs.quat_wxyz[0] >= 0 and obs.reproj_px < 0.1


def test_detect_marker_without_marker_reports_no_marker() -> None:
    img = np.random.default_rng(0).integers(80, 160, (CAM.height, CAM.width)).astype(np.uint8)
    obs = detect_marker(img, CAM, SPEC)
    assert isinstance(obs, MarkerObservation)
    assert not obs.detected and obs.status == "no_marker"
    assert np.all(np.isnan(obs.corners_px)) and obs.corners_px.shape == (4, 2)
    assert np.all(np.isnan(obs.p_cam_marker)) and np.isnan(obs.reproj_px)


def test_detect_marker_ignores_other_ids() -> None:
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[:3, 3] = [0.0, 0.0, 0.8]
    img = render_marker_image(CAM, T, MarkerSpec(marker_id=7), np.random.default_rng(0))
    assert not detect_marker(img, CAM, SPEC).detected
    assert detect_marker(img, CAM, MarkerSpec(marker_id=7)).detected


def _moving_poses(distance: float, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Poses of a marker drifting across the image, ~1-6 px per frame, as at 30 Hz."""
    T0 = random_marker_pose(CAM, SPEC, distance, rng)
    step = rng.normal(0.0, 0.004 * distance, 3) * [1, 1, 0.3]
    out = []
    for k in range(n):
        T = T0.copy()
        T[:3, 3] = T0[:3, 3] + k * step
        out.append(T)
    return out


@pytest.mark.parametrize("distance", [0.5, 1.0, 1.5])
def test_tracked_search_finds_every_marker_the_whole_image_search_finds(
    distance: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    windows: list[tuple[int, ...]] = []
    coarse = aruco._coarse_corners

    def spy(gray: np.ndarray, spec: MarkerSpec, full_px: int) -> np.ndarray | None:
        windows.append(gray.shape)
        return coarse(gray, spec, full_px)

    monkeypatch.setattr(aruco, "_coarse_corners", spy)
    rng = np.random.default_rng(int(distance * 100))
    near, found_whole, found_tracked = None, 0, 0
    for T in _moving_poses(distance, 8, rng) + _moving_poses(distance, 8, rng):
        img = _render("cutpipe", T, rng)
        whole = detect_marker(img, CAM, SPEC)
        tracked = detect_marker(img, CAM, SPEC, near_px=near)
        found_whole += whole.detected
        found_tracked += tracked.detected
        if tracked.detected:
            np.testing.assert_array_equal(tracked.corners_px, whole.corners_px)
            np.testing.assert_array_equal(tracked.p_cam_marker, whole.p_cam_marker)
            near = tracked.corners_px
    assert found_tracked == found_whole == 16
    # Every tracked search after the first tries a window first; the jump to the
    # second sequence may need the whole image, anything else should not.
    assert sum(w != (CAM.height, CAM.width) for w in windows) == 15
    assert len(windows) <= 16 + 1 + 15 + 1


def test_tracked_search_falls_back_to_the_whole_image_when_the_marker_moved_away() -> None:
    rng = np.random.default_rng(5)
    T = random_marker_pose(CAM, SPEC, 1.5, rng)
    img = _render("reference", T, rng)
    far = np.array([[10.0, 10.0], [40.0, 10.0], [40.0, 40.0], [10.0, 40.0]])
    if np.all(T[:2, 3] < 0):  # keep the stale window away from the marker
        far += [CAM.width - 60, CAM.height - 60]
    tracked = detect_marker(img, CAM, SPEC, near_px=far)
    whole = detect_marker(img, CAM, SPEC)
    assert tracked.detected and whole.detected
    np.testing.assert_array_equal(tracked.p_cam_marker, whole.p_cam_marker)
