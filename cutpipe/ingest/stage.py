"""The ingest stage: one recording -> the tables of a ``recording`` artifact.

Two passes over the container: the camera intrinsics first (detection needs
them before the first image), then every other topic of the topic map in one
stream, in which the images go to the parallel detector as they are read and
nothing else is held but the raw wrench bytes.

Fatal (IngestError): an unreadable container, no topic of the map present, a
required role absent, a topic of the map that cannot be read (its definition
does not parse; topics of no role are never read), a topic of an unexpected
type, a camera without
camera_info, two different samples with one stamp, NaN or infinite samples.
Counted: images without the marker, images that do not decode, wrench gaps,
and per topic the samples that arrived out of stamp order (sorted) and the
exact duplicates (dropped); each table is in increasing stamp order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.artifacts import ArtifactData
from cutpipe.core.camera import CAMERAS, CameraModel, ImageJob, MarkerSpec
from cutpipe.core.config import Config
from cutpipe.core.errors import IngestError
from cutpipe.core.progress import Progress
from cutpipe.ingest import decode, plausible
from cutpipe.ingest.containers import Recording, open_recording
from cutpipe.ingest.damping import damping_table
from cutpipe.ingest.detect_pool import DetectionRow, detect_jobs
from cutpipe.ingest.roles import lookalikes as _lookalikes
from cutpipe.ingest.roles import present_roles as _present_roles
from cutpipe.ingest.tables import joint_table as _joint_table
from cutpipe.ingest.tables import pose_rows as _pose_rows
from cutpipe.ingest.tables import pose_table as _pose_table
from cutpipe.ingest.tables import wrench_table as _wrench_table
from cutpipe.ingest.tf import TF_TOPICS, compose_chain, parse_chain

__all__ = ["INGEST_VERSION", "Detector", "Progress", "ingest_params", "ingest_recording"]

#: Detects the marker in every image (jobs, cameras, marker, on_done) -> rows in input order;
#: :func:`~cutpipe.ingest.detect_pool.detect_jobs` unless a runner passes another (a cluster).
Detector = Callable[
    [Iterable[ImageJob], Mapping[str, CameraModel], MarkerSpec, Callable[[int], None]],
    list[DetectionRow],
]

#: Bumped when ingest's output changes for the same input (part of the cache key).
INGEST_VERSION = 2


def ingest_params(config: Config) -> dict[str, Any]:
    """The parameters that determine ingest's output (hashed into the artifact key)."""
    params = config.params_of("marker", "topics")
    params["ingest"] = {
        "require": list(config.ingest.require),
        "force_range_n": config.ingest.force_range_n,
        "torque_range_nm": config.ingest.torque_range_nm,
        "version": INGEST_VERSION,
    }
    return params


def _camera_models(
    rec: Recording, config: Config, roles: dict[str, str], where: str
) -> dict[str, CameraModel]:
    models: dict[str, CameraModel] = {}
    for cam in CAMERAS:
        if cam not in roles:
            continue
        info_topic = config.topics.info(cam)
        if info_topic not in rec.topics:
            raise IngestError(
                f"{where}: {roles[cam]} has images but its camera_info topic {info_topic} "
                "is missing (intrinsics are needed to solve the marker pose)"
            )
        decode.check_type(rec.topics[info_topic], f"{cam}_info", where)
        for _, _, raw in rec.raw_messages([info_topic]):
            models[cam] = decode.camera_model_from_info(
                rec.deserialize(raw, info_topic), info_topic, where
            )
            break
    return models


def _observation_table(rows: list[Any]) -> pa.Table:
    n = len(rows)
    cols: dict[str, Any] = {
        "t_ns": np.fromiter((r.t_ns for r in rows), np.int64, n),
        "camera": [r.camera for r in rows],
        "detected": np.fromiter((r.detected for r in rows), np.bool_, n),
        "status": [r.status for r in rows],
    }
    corners = np.array([r.corners_px for r in rows], dtype=np.float64).reshape(n, 8)
    for i in range(4):
        cols[f"u{i}"] = corners[:, 2 * i]
        cols[f"v{i}"] = corners[:, 2 * i + 1]
    p = np.array([r.p_cam_marker for r in rows], dtype=np.float64).reshape(n, 3)
    q = np.array([r.quat_wxyz for r in rows], dtype=np.float64).reshape(n, 4)
    for j, a in enumerate("xyz"):
        cols[a] = p[:, j]
    for j, a in enumerate(("qw", "qx", "qy", "qz")):
        cols[a] = q[:, j]
    cols["reproj_px"] = np.fromiter((r.reproj_px for r in rows), np.float64, n)
    return pa.table(cols)


def ingest_recording(
    path: Path, config: Config, progress: Progress | None = None, detect: Detector | None = None
) -> ArtifactData:
    """Read one recording and detect the marker in every image.

    Parameters
    ----------
    path : a ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag directory
    config : topic map, marker and ``[ingest]`` parameters
    progress : callbacks for a progress bar over the images
    detect : the detector of the images (default: a local process pool)

    Returns
    -------
    ArtifactData of kind ``recording`` (tables as in ``schemas/recording.v1.json``)
    """
    progress = progress or Progress()
    where = path.name
    with open_recording(path) as rec:
        roles = _present_roles(rec, config, where)
        cameras = _camera_models(rec, config, roles, where)
        topic_role = {topic: role for role, topic in roles.items()}
        chain = parse_chain(config.topics.flange_pose) if "flange_pose" in roles else None
        if chain is not None and TF_TOPICS[1] in rec.topics:
            topic_role[TF_TOPICS[1]] = "tf_static"
        raw_wrench: list[bytes | memoryview] = []
        poses: list[Any] = []
        tf_static: list[Any] = []
        tool: list[Any] = []
        joints: list[Any] = []
        damping: list[Any] = []
        n_images = sum(rec.topics[roles[c]].count for c in cameras)
        progress.start("detecting markers", n_images)

        def images() -> Iterator[ImageJob]:
            for topic, _, raw in rec.raw_messages(list(topic_role)):
                role = topic_role[topic]
                if role == "wrench":
                    raw_wrench.append(raw)
                elif role == "flange_pose":
                    poses.append(rec.deserialize(raw, topic))
                elif role == "tf_static":
                    tf_static.append(rec.deserialize(raw, topic))
                elif role == "tool_pose":
                    tool.append(rec.deserialize(raw, topic))
                elif role == "joint_states":
                    joints.append(rec.deserialize(raw, topic))
                elif role == "arm_damping":
                    damping.append(rec.deserialize(raw, topic))
                else:
                    msg = rec.deserialize(raw, topic)
                    yield decode.image_job_from_msg(
                        msg, rec.topics[topic].msgtype, role, topic, where
                    )

        if detect is not None:
            rows = detect(images(), cameras, config.marker, progress.advance)
        else:
            # Without a configured count, the pool is started only when it pays for itself.
            rows = detect_jobs(
                images(),
                cameras,
                config.marker,
                workers=config.ingest.workers or None,
                n_jobs=n_images,
                on_done=progress.advance,
            )
        tables: dict[str, pa.Table] = {}
        report: dict[str, Any] = {
            "source": str(path),
            "topics": {t: {"type": i.msgtype, "count": i.count} for t, i in rec.topics.items()},
            "roles_present": sorted(roles),
            "not_readable": sorted(rec.refused),
            "warnings": [*rec.warnings, *_lookalikes(rec, config, roles)],
        }
        if rec.recovery is not None:
            report["recovered"] = rec.recovery
        limits = plausible.Limits(
            force_range_n=config.ingest.force_range_n, torque_range_nm=config.ingest.torque_range_nm
        )
        if "wrench" in roles:
            tables["wrench"], report["wrench"] = _wrench_table(
                raw_wrench, rec.topics[roles["wrench"]].encoding, roles["wrench"], where, limits
            )
            _warn_dropped(report, roles["wrench"], report["wrench"]["dropped"])
        timing: dict[str, dict[str, int]] = {}
        if "wrench" in roles:
            timing[roles["wrench"]] = {
                k: report["wrench"][k] for k in ("out_of_order", "duplicates")
            }
        if "flange_pose" in roles:
            if chain is not None:
                tf = compose_chain(poses, tf_static, config.topics.flange_pose, where)
                tf_pose = (tf.t_ns, tf.p, tf.quat_wxyz, np.ones(len(tf.t_ns)))
                tables["flange_pose"], timing[roles["flange_pose"]], dropped = _pose_rows(
                    *tf_pose, config.topics.flange_pose, where, limits
                )
            else:
                tables["flange_pose"], timing[roles["flange_pose"]], dropped = _pose_table(
                    poses, roles["flange_pose"], where, limits
                )
            report["flange_pose"] = {"samples": tables["flange_pose"].num_rows, "dropped": dropped}
            _warn_dropped(report, roles["flange_pose"], dropped)
            if chain is not None:
                report["flange_pose"]["tf"] = tf.report
                if n := tf.report["left_out_gaps"]:
                    report["warnings"].append(
                        f"/tf: {n} stamps of the chain {tf.report['chain']} left out (a transform "
                        f"missing for more than {tf.report['max_gap_s']:g} s around them)"
                    )
        if "tool_pose" in roles:
            tables["tool_pose"], timing[roles["tool_pose"]], dropped = _pose_table(
                tool, roles["tool_pose"], where, limits
            )
            report["tool_pose"] = {"samples": tables["tool_pose"].num_rows, "dropped": dropped}
            _warn_dropped(report, roles["tool_pose"], dropped)
        if "joint_states" in roles:
            tables["joint_states"], timing[roles["joint_states"]] = _joint_table(
                joints, roles["joint_states"], where
            )
        if "arm_damping" in roles:
            tables["arm_damping"], timing[roles["arm_damping"]] = damping_table(
                damping, roles["arm_damping"], where
            )
    if cameras:
        tables["camera_info"] = _camera_table(cameras)
        tables["marker_observations"], report["cameras"] = _observations(rows, roles, where)
        for cam, counts in report["cameras"].items():
            timing[roles[cam]] = {k: counts.pop(k) for k in ("out_of_order", "duplicates")}
            if counts["corrupt"]:
                report["warnings"].append(
                    f"{roles[cam]}: {counts['corrupt']} corrupt JPEG images (libjpeg reported "
                    "damaged data) not used"
                )
            if counts["detected"] == 0:
                report["warnings"].append(
                    f"{roles[cam]}: marker {config.marker.marker_id} never detected"
                )
    report["timing"] = timing
    for topic, c in timing.items():
        if c["out_of_order"] or c["duplicates"]:
            report["warnings"].append(
                f"{topic}: {c['out_of_order']} samples out of stamp order (sorted), "
                f"{c['duplicates']} exact duplicates (dropped)"
            )
    return ArtifactData(kind="recording", tables=tables, report=report)


def _warn_dropped(report: dict[str, Any], topic: str, dropped: dict[str, int]) -> None:
    if n := sum(dropped.values()):
        why = ", ".join(f"{c} {r}" for r, c in dropped.items() if c)
        report["warnings"].append(f"{topic}: {n} implausible samples dropped ({why})")


def _camera_table(cameras: dict[str, CameraModel]) -> pa.Table:
    cams = sorted(cameras)
    return pa.table(
        {
            "camera": cams,
            "width": pa.array([cameras[c].width for c in cams], pa.int32()),
            "height": pa.array([cameras[c].height for c in cams], pa.int32()),
            "K": pa.array(
                [cameras[c].K.reshape(9).tolist() for c in cams], pa.list_(pa.float64(), 9)
            ),
            "D": [cameras[c].D.tolist() for c in cams],
            "distortion_model": [cameras[c].distortion_model for c in cams],
        }
    )


def _observations(
    rows: list[Any], roles: dict[str, str], where: str
) -> tuple[pa.Table, dict[str, dict[str, int]]]:
    table = _observation_table(rows)
    counts: dict[str, dict[str, int]] = {}
    cams = np.asarray(table.column("camera").to_pylist())
    t = table.column("t_ns").to_numpy()
    corners = np.column_stack(
        [table.column(f"{a}{i}").to_numpy() for i in range(4) for a in ("u", "v")]
    ).reshape(len(t), 8)
    keep: list[np.ndarray] = []
    orders = {}
    for cam in CAMERAS:
        sel = np.flatnonzero(cams == cam)
        if cam in roles:
            orders[cam] = decode.order_stamps(t[sel], corners[sel], roles[cam], where)
            keep.append(sel[orders[cam].index])
    idx = np.concatenate(keep) if keep else np.zeros(0, np.int64)
    idx = idx[np.lexsort((cams[idx], t[idx]))]
    table = table.take(pa.array(idx))
    cams = np.asarray(table.column("camera").to_pylist())
    status = np.asarray(table.column("status").to_pylist())
    for cam in CAMERAS:
        if cam not in roles:
            continue
        sel = cams == cam
        counts[cam] = {
            **orders[cam].as_dict(),
            "images": int(sel.sum()),
            "detected": int(np.sum(sel & (status == "ok"))),
            "no_marker": int(np.sum(sel & (status == "no_marker"))),
            "undecodable": int(np.sum(sel & (status == "undecodable"))),
            "corrupt": int(np.sum(sel & (status == "corrupt"))),
        }
    return table, counts
