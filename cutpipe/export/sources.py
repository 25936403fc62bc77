"""Where an export's data comes from: demos, their recordings, the camera images.

A ``demo`` artifact names its inputs in its manifest: the ``recording``
artifact it was aligned from and the ``calibration``. The recording artifact
holds the marker detections, not the images, and names the container it was
ingested from (``.mcap``, ``.bag``, bag folder) with its content hash: the
images are read from there, through the topic map the recording was ingested
with. Paths in manifests are as given to the command that wrote them
(relative to where it ran); a path that does not resolve is looked for beside
the artifact, then by content hash in the artifact's store.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact, hash_path, open_artifact
from cutpipe.core.camera import CAMERAS, ImageJob
from cutpipe.core.fields import entries, input_path, inputs, optional_field
from cutpipe.core.fields import field as manifest_field
from cutpipe.core.follow import find_input
from cutpipe.export.errors import ExportError
from cutpipe.ingest import decode
from cutpipe.ingest.containers import open_recording

__all__ = [
    "CameraImages",
    "DemoSource",
    "demo_sources",
    "read_camera_images",
    "resolve_demos",
]


@dataclass(frozen=True)
class DemoSource:
    """A demo and what it came from (``None`` where an input was not found)."""

    demo: Artifact
    recording: Artifact | None
    container: Path | None
    calibration: Artifact | None
    aligned_set: str | None = None


@dataclass
class CameraImages:
    """The still-encoded images of one camera, in stamp order."""

    t_ns: NDArray[np.int64]
    jobs: list[ImageJob] = field(repr=False)


def _find(art: Artifact, name: str, kind: str) -> Artifact | None:
    """The input ``name`` of ``art``, verified (:func:`cutpipe.core.follow.find_input`)."""
    if name not in inputs(art.manifest, art.path):
        return None
    return find_input(art, name, kind)


def resolve_demos(paths: Sequence[Path]) -> list[tuple[Artifact, str | None]]:
    """``demo`` artifacts from demo and ``aligned_set`` folders, in order, each once.

    Returns
    -------
    list of (demo artifact, the aligned set it came through or None)
    """
    out: list[tuple[Artifact, str | None]] = []
    seen: set[str] = set()
    for p in paths:
        art = open_artifact(Path(p), ("demo", "aligned_set"))
        found: list[tuple[Artifact, str | None]] = []
        if art.kind == "demo":
            found.append((art, None))
        else:
            for name in sorted(entries(art.manifest, "inputs", art.path)):
                demo = _find(art, name, "demo")
                if demo is None:
                    raise ExportError(
                        f"{art.path}: its input {name} is not found "
                        "(not there, not beside it, no demo of that content hash in its store)"
                    )
                found.append((demo, str(art.path)))
        for demo, via in found:
            if demo.content_hash not in seen:
                seen.add(demo.content_hash)
                out.append((demo, via))
    if not out:
        raise ExportError("no demos given")
    return out


def demo_sources(
    demos: Sequence[tuple[Artifact, str | None]], need_images: bool
) -> list[DemoSource]:
    """Find each demo's recording artifact, container and calibration.

    Raises
    ------
    ExportError
        ``need_images`` and a recording or its container is missing or changed.
    """
    out = []
    for demo, via in demos:
        name = optional_field(demo.manifest, "report.name", str, demo.path, demo.path.name)
        rec = _find(demo, "recording", "recording")
        cal = _find(demo, "calibration", "calibration")
        container = None
        if rec is not None:
            ref = inputs(rec.manifest, rec.path).get("recording", {})
            container = _container(ref, rec.path, need_images, str(name))
        if need_images and container is None:
            holder = demo if rec is None else rec
            what = "its recording artifact" if rec is None else "the recording"
            what += f" {input_path(holder.manifest, 'recording', holder.path)}"
            raise ExportError(
                f"demo {name} ({demo.path}): {what} is not found, so its camera images are not "
                "either; run from the folder the demos were ingested in, or pass --no-videos"
            )
        out.append(DemoSource(demo, rec, container, cal, via))
    return out


def _container(ref: dict[str, Any], near: Path, check: bool, name: str) -> Path | None:
    """The container a recording artifact was ingested from: at its path (relative to
    where ingest ran, or to a folder above the artifact), its content hash checked."""
    given = Path(str(ref.get("path", "")))
    cands = (
        [given] if given.is_absolute() else [given, *(a / given for a in near.resolve().parents)]
    )
    for cand in cands:
        if not cand.exists():
            continue
        if not check:
            return cand
        if hash_path(cand) == ref.get("content_hash"):
            return cand
        raise ExportError(
            f"demo {name}: recording {cand} changed since it was ingested "
            "(content hash differs); re-run cutpipe align, or pass --no-videos"
        )
    return None


def camera_topics(recording: Artifact) -> dict[str, str]:
    """The image topic of each camera the recording was ingested with (and has)."""
    m, where = recording.manifest, recording.path
    topics: dict[str, Any] = {}
    if "topics" in m.get("params", {}):
        topics = manifest_field(m, "params.topics", dict, where)
    present = list(CAMERAS)
    if "roles_present" in recording.report:
        present = manifest_field(m, "report.roles_present", list, where)
    return {
        c: str(topics[f"{c}_image"]) for c in CAMERAS if c in present and f"{c}_image" in topics
    }


def read_camera_images(container: Path, topics: dict[str, str]) -> dict[str, CameraImages]:
    """Every image of the given cameras in a container, still encoded, by camera.

    Parameters
    ----------
    container : a ``.mcap``, ``.bag`` or ROS 2 bag folder
    topics : camera -> image topic (``sensor_msgs/CompressedImage`` or ``Image``)
    """
    jobs: dict[str, list[ImageJob]] = {c: [] for c in topics}
    with open_recording(container) as rec:
        present = {c: t for c, t in topics.items() if t in rec.topics}
        role = {t: c for c, t in present.items()}
        for topic, _, raw in rec.raw_messages(list(present.values())):
            msg = rec.deserialize(raw, topic)
            jobs[role[topic]].append(
                decode.image_job_from_msg(
                    msg, rec.topics[topic].msgtype, role[topic], topic, container.name
                )
            )
    out = {}
    for cam, js in jobs.items():
        if not js:
            continue
        js.sort(key=lambda j: j.t_ns)
        out[cam] = CameraImages(np.array([j.t_ns for j in js], dtype=np.int64), js)
    return out
