"""Images: dropouts are exactly the frames where the marker is not visible."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from cutpipe.core.camera import CameraModel, MarkerSpec
from cutpipe.synth.render import marker_visible

from .helpers import load_truth, read_messages


def _detector() -> cv2.aruco.ArucoDetector:
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250)
    return cv2.aruco.ArucoDetector(d, cv2.aruco.DetectorParameters())


def _check(recording: Path) -> tuple[int, int]:
    info, arrays = load_truth(recording)
    spec = MarkerSpec(info["marker"]["dictionary"], info["marker"]["id"], info["marker"]["size_m"])
    cams = [
        CameraModel(np.array(c["K"]), np.array(c["D"]), c["width"], c["height"])
        for c in (info["cameras"]["cam1"], info["cameras"]["cam2"])
    ]
    truth = {
        (int(t), int(k)): (bool(v), bool(o), T)
        for t, k, v, o, T in zip(
            arrays["image_t_ns"],
            arrays["image_camera"],
            arrays["image_visible"],
            arrays["image_occluded"],
            arrays["image_T_cam_marker"],
            strict=True,
        )
    }
    detector = _detector()
    n_drop = n_occ = 0
    seen = set()
    for topic, t, msg in read_messages(recording):
        if not topic.endswith("/image_raw/compressed"):
            continue
        k = int(topic[4]) - 1
        visible, occluded, T = truth[(t, k)]
        seen.add((t, k))
        assert msg.format == "jpeg"
        assert visible == (marker_visible(cams[k], T, spec) and not occluded)
        img = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), cv2.IMREAD_GRAYSCALE)
        assert img.shape == (cams[k].height, cams[k].width)
        _, ids, _ = detector.detectMarkers(img)
        detected = ids is not None and spec.marker_id in ids.ravel()
        assert detected == visible, (topic, t)
        n_drop += not visible
        n_occ += occluded
    assert seen == set(truth)
    return n_drop, n_occ


def test_rendered_dropouts_are_exactly_the_frames_without_a_visible_marker(
    demo_mcaps: list[Path], calibration_mcap: Path
) -> None:
    drops = [_check(rec) for rec in [*demo_mcaps, calibration_mcap]]
    assert sum(n for n, _ in drops) > 0
    assert sum(o for _, o in drops) > 0


def test_camera_streams_are_asynchronous(calibration_mcap: Path) -> None:
    info, arrays = load_truth(calibration_mcap)
    t1 = arrays["image_t_ns"][arrays["image_camera"] == 0]
    t2 = arrays["image_t_ns"][arrays["image_camera"] == 1]
    assert not set(t1.tolist()) & set(t2.tolist())
    assert info["camera_phase_s"][0] != info["camera_phase_s"][1]
