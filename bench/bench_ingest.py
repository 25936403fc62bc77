"""`cutpipe ingest` of a 60 s recording against the bare library loops, in the same run.

The recording is generated once (cached under ``--cache``): a 60.6 s
calibration session, wrench 1 kHz, flange pose 100 Hz, two cameras 30 Hz at
1280x720 JPEG, standalone MCAP (ROS 2 CDR).

Figures:
- wrench msgs/s: cutpipe's ingest of the wrench topic alone (read, decode,
  validate, Parquet, manifest, atomic write) against rosbags' bare
  ``AnyReader.messages`` byte loop over the same topic;
- detection frames/s: cutpipe's whole ingest (every topic, every image,
  edge-refined detection over all cores) against a single-process bare loop
  (AnyReader + deserialise + ``cv2.imdecode`` + ``detectMarkers`` +
  ``solvePnP``, no refinement) over the same images.

Usage: .venv/bin/python bench/bench_ingest.py [--cache DIR] [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.core.artifacts import InputRef, Store  # noqa: E402
from cutpipe.core.config import Config, TopicMap  # noqa: E402
from cutpipe.ingest.aruco import marker_object_points  # noqa: E402
from cutpipe.ingest.detect_pool import usable_cores  # noqa: E402
from cutpipe.ingest.stage import ingest_params, ingest_recording  # noqa: E402
from cutpipe.synth import CalibrationParams, generate_calibration  # noqa: E402

WRENCH = "/ft_sensor/wrench"
IMAGES = ("/cam1/image_raw/compressed", "/cam2/image_raw/compressed")


def recording(cache: Path) -> Path:
    params = CalibrationParams(n_poses=28, camera_rate_hz=30.0, scale=1.0, jpeg_quality=90)
    path = cache / "calibration_seed1.mcap"
    if not path.exists():
        print("generating the 60 s recording (once) ...", flush=True)
        generate_calibration(cache, seed=1, fmt="mcap", params=params)
    return path


def bare_wrench(path: Path) -> tuple[int, float]:
    t0 = time.perf_counter()
    n = 0
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == WRENCH]
        for _ in reader.messages(connections=conns):
            n += 1
    return n, time.perf_counter() - t0


def cutpipe_wrench(path: Path, store: Path) -> tuple[int, float]:
    none = {k: f"/absent/{k}" for k in ("cam1_image", "cam2_image", "flange_pose",
                                        "joint_states")}
    cfg = Config(topics=TopicMap(**none))
    t0 = time.perf_counter()
    data = ingest_recording(path, cfg)
    Store(store).write(data, key=f"{time.time_ns():064x}", params=ingest_params(cfg),
                       inputs={"recording": InputRef(str(path), "0" * 64)})
    return data.tables["wrench"].num_rows, time.perf_counter() - t0


def bare_detection(path: Path) -> tuple[int, float]:
    cfg = Config()
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, cfg.marker.dictionary))
    detector = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters())
    obj = marker_object_points(cfg.marker.size_m)
    t0 = time.perf_counter()
    n = 0
    with AnyReader([path]) as reader:
        K, D = {}, {}
        for c, _, raw in reader.messages([c for c in reader.connections
                                          if c.topic.endswith("camera_info")]):
            msg = reader.deserialize(raw, c.msgtype)
            K[c.topic.split("/")[1]] = msg.k.reshape(3, 3)
            D[c.topic.split("/")[1]] = msg.d
        for c, _, raw in reader.messages([c for c in reader.connections if c.topic in IMAGES]):
            msg = reader.deserialize(raw, c.msgtype)
            gray = cv2.imdecode(msg.data, cv2.IMREAD_GRAYSCALE)
            corners, ids, _ = detector.detectMarkers(gray)
            cam = c.topic.split("/")[1]
            if ids is not None:
                cv2.solvePnP(obj, corners[0].reshape(4, 2), K[cam], D[cam],
                             flags=cv2.SOLVEPNP_IPPE_SQUARE)
            n += 1
    return n, time.perf_counter() - t0


def cutpipe_full(path: Path, store: Path) -> tuple[int, float]:
    cfg = Config()
    t0 = time.perf_counter()
    data = ingest_recording(path, cfg)
    Store(store).write(data, key=f"{time.time_ns():064x}", params=ingest_params(cfg),
                       inputs={"recording": InputRef(str(path), "0" * 64)})
    return data.tables["marker_observations"].num_rows, time.perf_counter() - t0


def best(fn, *args, repeat: int) -> tuple[int, float]:  # type: ignore[no-untyped-def]
    runs = [fn(*args) for _ in range(repeat)]
    return runs[0][0], min(r[1] for r in runs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "cutpipe-bench")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    path = recording(args.cache)
    mb = path.stat().st_size / 1e6
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp)
        n_w, t_bare = best(bare_wrench, path, repeat=args.repeat)
        n_w2, t_cut = best(cutpipe_wrench, path, store, repeat=args.repeat)
        assert n_w == n_w2
        n_i, t_det_bare = best(bare_detection, path, repeat=1)
        n_i2, t_full = best(cutpipe_full, path, store, repeat=1)
        assert n_i == n_i2
    print(f"recording: {path.name}, {mb:.0f} MB, {n_w} wrench msgs, {n_i} images; "
          f"{usable_cores()} cores")
    print(f"wrench  bare AnyReader byte loop : {n_w / t_bare:10,.0f} msgs/s")
    print(f"wrench  cutpipe ingest (to store): {n_w / t_cut:10,.0f} msgs/s   "
          f"ratio {t_bare / t_cut:.2f}")
    print(f"images  bare 1-process loop      : {n_i / t_det_bare:10,.1f} frames/s")
    print(f"images  cutpipe whole ingest     : {n_i / t_full:10,.1f} frames/s   "
          f"ratio {t_det_bare / t_full:.2f}  ({t_full:.1f} s for the recording)")


if __name__ == "__main__":
    main()
