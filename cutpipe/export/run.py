"""The writer of ``cutpipe export lerobot``: demos -> a LeRobot v3.0 dataset folder.

Everything is written into a hidden temporary folder beside ``--out`` and
renamed into place at the end, so a failed export leaves nothing (and an
earlier export stays as it was). ``--out`` must be new (or an empty folder),
or a previous cutpipe export, recognised by its ``meta/cutpipe.json``: that
one is replaced; any other existing folder is refused, never deleted.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cutpipe import __version__
from cutpipe.core.artifacts import Artifact
from cutpipe.core.fields import inputs as manifest_inputs
from cutpipe.core.fields import optional_field
from cutpipe.core.outdir import check_output_folder
from cutpipe.core.tmpfiles import old_path, sweep_own_temporaries, temp_path
from cutpipe.export import layout
from cutpipe.export.cameras import CameraWriter, camera_sizes, video_key
from cutpipe.export.episodes import PHASE, Episode, data_table, phase_segments, resample_demo
from cutpipe.export.errors import ExportError
from cutpipe.export.params import ExportParams
from cutpipe.export.sources import (
    DemoSource,
    camera_topics,
    demo_sources,
    read_camera_images,
    resolve_demos,
)
from cutpipe.export.stats import histogram_stats, vector_stats
from cutpipe.export.video import video_info
from cutpipe.ingest.stage import Progress

__all__ = [
    "MARKER",
    "WRITER",
    "ExportPlan",
    "ExportResult",
    "check_out",
    "demo_table",
    "plan_export",
    "run_export",
    "write_export",
]

MARKER = "meta/cutpipe.json"
WRITER = "cutpipe export lerobot"
ACTION_DOC = (
    "action = the next frame's flange pose x y z qw qx qy qz (T_world_flange, m); "
    "the last frame of an episode repeats its own pose"
)
STATE_DOC = (
    "observation.state = fused flange pose x y z qw qx qy qz (T_world_flange, m, unit quaternion) "
    "and the wrench at the flange fx fy fz tx ty tz (N, N*m), bias and tool gravity removed"
)
#: Estimated bytes per data row (two float32 vectors, five scalars), for file rollover.
ROW_BYTES = 4 * 20 + 4 + 8 * 4


@dataclass(frozen=True)
class ExportResult:
    path: Path
    episodes: int
    frames: int
    videos: tuple[str, ...]
    report: dict[str, Any]


def check_out(out: Path) -> None:
    """Refuse an ``--out`` that is a link, lies in an artifact, or is neither new, empty
    nor a cutpipe export."""
    check_output_folder(out, "LeRobot export folder", "--out")  # links, artifacts, files
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return
    marker = out / MARKER
    try:
        ours = out.is_dir() and json.loads(marker.read_text()).get("writer") == WRITER
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        raise ExportError(
            f"--out {out}: exists and is not a cutpipe LeRobot export (no {MARKER}); "
            "give a new folder"
        )


def _ref(art: Artifact | None) -> dict[str, str] | None:
    return None if art is None else {"path": str(art.path), "content_hash": art.content_hash}


def _data_files(episodes: Sequence[Episode]) -> list[tuple[int, int]]:
    """(chunk, file) of each episode's rows: a new file once one holds data_files_size_in_mb."""
    out, size, file = [], 0, 0
    for e in episodes:
        if size and size + e.length * ROW_BYTES > layout.DATA_FILES_SIZE_IN_MB * 2**20:
            file, size = file + 1, 0
        out.append((file // layout.CHUNKS_SIZE, file % layout.CHUNKS_SIZE))
        size += e.length * ROW_BYTES
    return out


def _vector_stats(table: pa.Table) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for name in table.column_names:
        col = table.column(name).combine_chunks()
        if pa.types.is_fixed_size_list(col.type):
            values = col.flatten().to_numpy().reshape(len(col), col.type.list_size)
        else:
            values = col.to_numpy()
        out[name] = vector_stats(values)
    return out


def _json_stats(stats: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, Any]]:
    return {f: {k: np.asarray(v).tolist() for k, v in s.items()} for f, s in stats.items()}


def _calibration(art: Artifact) -> dict[str, Any]:
    arrays = art.arrays("calibration")
    return {"path": str(art.path), "arrays": {k: v.tolist() for k, v in sorted(arrays.items())}}


def _write(
    root: Path, sources: Sequence[DemoSource], episodes: Sequence[Episode],
    params: ExportParams, progress: Progress,
) -> ExportResult:  # fmt: skip
    (root / "meta").mkdir(parents=True)
    topics = [camera_topics(s.recording) if s.recording else {} for s in sources]
    cams = camera_sizes([s.recording for s in sources], topics) if params.videos else {}
    writers = {c: CameraWriter(root, c, size, params) for c, size in cams.items()}
    files = _data_files(episodes)
    rows: list[dict[str, Any]] = []
    ep_stats: list[dict[str, dict[str, np.ndarray]]] = []
    ep_reports: list[dict[str, Any]] = []
    tables: dict[tuple[int, int], list[pa.Table]] = {}
    index = 0
    progress.start("export", len(episodes))
    for i, (src, ep, (chunk, file)) in enumerate(zip(sources, episodes, files, strict=True)):
        table = data_table([ep], params.fps, i, index)
        tables.setdefault((chunk, file), []).append(table)
        row: dict[str, Any] = {
            "episode_index": i, "tasks": [params.task], "length": ep.length,
            "data/chunk_index": chunk, "data/file_index": file,
            "dataset_from_index": index, "dataset_to_index": index + ep.length,
        }  # fmt: skip
        cam_reports: dict[str, Any] = {}
        if writers:
            images = read_camera_images(src.container, topics[i]) if src.container else {}
            for cam, w in writers.items():
                res = w.add_episode(ep.t_ns, images.get(cam), f"demo {ep.name} {cam}")
                row.update(res["columns"])
                cam_reports[cam] = {"topic": topics[i].get(cam), **res["report"]}
        row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = 0, 0
        stats = _vector_stats(table)
        for cam, w in writers.items():
            stats[video_key(cam)] = histogram_stats(w.histograms[i], w.sampled[i])
        rows.append(row)
        ep_stats.append(stats)
        rec_ins = (
            manifest_inputs(src.recording.manifest, src.recording.path) if src.recording else {}
        )
        ep_reports.append(
            {
                "episode_index": i, "name": ep.name, "frames": ep.length,
                "t0_ns": int(ep.t_ns[0]), "t_end_ns": int(ep.t_ns[-1]),
                "demo": _ref(src.demo), "aligned_set": src.aligned_set,
                "recording_artifact": _ref(src.recording),
                "recording": rec_ins.get("recording") if src.recording else None,
                "calibration": manifest_inputs(src.demo.manifest, src.demo.path).get("calibration"),
                "images_read_from": str(src.container) if src.container and writers else None,
                "cameras": cam_reports, "phases": phase_segments(ep.phase),
            }
        )  # fmt: skip
        index += ep.length
        progress.advance(1)
    for w in writers.values():
        w.close()
    for (chunk, file), parts in tables.items():
        path = root / layout.DATA_PATH.format(chunk_index=chunk, file_index=file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.concat_tables(parts), path)
    everything = pa.concat_tables([t for parts in tables.values() for t in parts])
    stats = _vector_stats(everything)
    for cam, w in writers.items():
        total = np.sum(np.stack(w.histograms), axis=0)
        stats[video_key(cam)] = histogram_stats(total, int(sum(w.sampled)))
    vinfo = {
        video_key(c): video_info(w.files[0], params.gop, params.crf) for c, w in writers.items()
    }
    feats = layout.features(vinfo)
    info = layout.info(
        fps=params.fps, robot_type=params.robot_type, total_episodes=len(episodes),
        total_frames=index, feats=feats,
    )  # fmt: skip
    ep_path = root / layout.EPISODES_PATH.format(chunk_index=0, file_index=0)
    ep_path.parent.mkdir(parents=True)
    pq.write_table(layout.episodes_table(rows, ep_stats), ep_path)
    pq.write_table(layout.tasks_table([params.task]), root / "meta" / "tasks.parquet")
    for name, doc in (("info.json", info), ("stats.json", _json_stats(stats))):
        text = json.dumps(doc, indent=4, ensure_ascii=False)  # as LeRobot's write_json
        (root / "meta" / name).write_text(text + "\n", encoding="utf-8")
    cals = {}
    for s in sources:
        if s.calibration is not None and s.calibration.content_hash not in cals:
            cals[s.calibration.content_hash] = _calibration(s.calibration)
    sidecar = {
        "writer": WRITER, "format_version": 1, "cutpipe_version": __version__,
        "params": params.as_dict(), "state": STATE_DOC, "action": ACTION_DOC,
        "video_encoder": next(iter(writers.values())).encoder if writers else None,
        "cameras": {c: {"height": h, "width": w} for c, (h, w) in cams.items()},
        "episodes": ep_reports, "calibrations": cals,
    }  # fmt: skip
    text = json.dumps(sidecar, indent=2, sort_keys=True, ensure_ascii=False)
    (root / MARKER).write_text(text + "\n", encoding="utf-8")
    return ExportResult(root, len(episodes), index, tuple(vinfo), sidecar)


def demo_table(demo: Artifact) -> pa.Table:
    """A demo's table, with its ``phase`` column when the file has one (the published
    schema may not list it yet; extra columns are otherwise dropped on reading)."""
    table = demo.table("demo")
    file = demo.path / "demo.parquet"
    if PHASE not in table.column_names and PHASE in pq.read_schema(file).names:
        table = table.append_column(PHASE, pq.read_table(file, columns=[PHASE]).column(PHASE))
    return table


def _fsync_tree(root: Path) -> None:
    for p in sorted(root.rglob("*")):
        if p.is_file():
            with p.open("rb") as fh:
                os.fsync(fh.fileno())


@dataclass(frozen=True)
class ExportPlan:
    """Everything checked and resampled, nothing written yet."""

    out: Path
    params: ExportParams
    sources: tuple[DemoSource, ...]
    episodes: tuple[Episode, ...]


def plan_export(inputs: Sequence[Path], out: Path, params: ExportParams) -> ExportPlan:
    """Check ``--out`` and every input, resample the demos: what can be refused, before writing.

    Parameters
    ----------
    inputs : demo or aligned_set artifact folders; an aligned set stands for its demos
        (each demo once, in the order given)
    out : the dataset folder to write (new, empty, or a previous cutpipe export)
    params : ExportParams
    """
    out = Path(out)
    check_out(out)
    sources = demo_sources(resolve_demos(inputs), params.videos)
    episodes = [
        resample_demo(
            demo_table(s.demo),
            params.fps,
            optional_field(s.demo.manifest, "report.name", str, s.demo.path, str(i)),
        )
        for i, s in enumerate(sources)
    ]
    return ExportPlan(out, params, tuple(sources), tuple(episodes))


def write_export(plan: ExportPlan, progress: Progress | None = None) -> ExportResult:
    """Write a planned export into a temporary folder beside ``--out``, then rename it there."""
    out = plan.out
    check_out(out)
    sweep_own_temporaries(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp, old = temp_path(out), old_path(out)
    try:
        result = _write(tmp, plan.sources, plan.episodes, plan.params, progress or Progress())
        _fsync_tree(tmp)
        if out.exists():
            os.rename(out, old)
        os.rename(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    shutil.rmtree(old, ignore_errors=True)
    return ExportResult(out, result.episodes, result.frames, result.videos, result.report)


def run_export(
    inputs: Sequence[Path], out: Path, params: ExportParams, progress: Progress | None = None
) -> ExportResult:
    """Export demos as a LeRobot v3.0 dataset: :func:`plan_export`, then :func:`write_export`."""
    return write_export(plan_export(inputs, out, params), progress)
