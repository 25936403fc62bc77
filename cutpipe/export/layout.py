"""The LeRobot v3.0 dataset layout: paths, ``info.json``, ``tasks`` and ``episodes`` tables (pure).

Field names, dtypes and path templates are those of LeRobot's own writer
(``lerobot/datasets/utils.py``, ``lerobot_dataset.py``, ``video_utils.py`` and
the v2.1 → v3.0 conversion script)::

    meta/info.json                      codebase_version "v3.0", features, templates
    meta/stats.json                     feature -> min max mean std count q01 q10 q50 q90 q99
    meta/tasks.parquet                  task (the pandas index) -> task_index
    meta/episodes/chunk-000/file-000.parquet
                                        one row per episode: its frames in the shared
                                        data file (dataset_from_index, dataset_to_index),
                                        its span in each shared video file
                                        (videos/<key>/from_timestamp, to_timestamp),
                                        stats/<feature>/<stat>
    data/chunk-000/file-000.parquet     one row per frame
    videos/<key>/chunk-000/file-000.mp4 the frames of consecutive episodes, back to back
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.export.episodes import ACTION_NAMES, STATE_NAMES

__all__ = [
    "CHUNKS_SIZE",
    "CODEBASE_VERSION",
    "DATA_FILES_SIZE_IN_MB",
    "DATA_PATH",
    "EPISODES_PATH",
    "VIDEO_FILES_SIZE_IN_MB",
    "VIDEO_PATH",
    "episodes_table",
    "features",
    "info",
    "tasks_table",
]

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
SCALARS = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def features(videos: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """``info.json``'s ``features``, in LeRobot's order (user features, then the defaults).

    Parameters
    ----------
    videos : mapping of video key to its ``info`` block (``video.height`` …)
    """
    out: dict[str, Any] = {
        "observation.state": {
            "dtype": "float32",
            "shape": [len(STATE_NAMES)],
            "names": list(STATE_NAMES),
        },
        "action": {"dtype": "float32", "shape": [len(ACTION_NAMES)], "names": list(ACTION_NAMES)},
    }
    for key, vinfo in videos.items():
        out[key] = {
            "dtype": "video",
            "shape": [vinfo["video.height"], vinfo["video.width"], 3],
            "names": ["height", "width", "channels"],
            "info": dict(vinfo),
        }
    out["timestamp"] = {"dtype": "float32", "shape": [1], "names": None}
    for k in SCALARS[1:]:
        out[k] = {"dtype": "int64", "shape": [1], "names": None}
    return out


def info(
    *, fps: int, robot_type: str, total_episodes: int, total_frames: int, feats: dict[str, Any]
) -> dict[str, Any]:
    """``meta/info.json`` (one task, one ``train`` split of every episode)."""
    has_video = any(f["dtype"] == "video" for f in feats.values())
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": total_episodes,
        "total_frames": total_frames,
        "total_tasks": 1,
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
        "fps": fps,
        "splits": {"train": f"0:{total_episodes}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH if has_video else None,
        "features": feats,
    }


def tasks_table(tasks: Sequence[str]) -> pa.Table:
    """``meta/tasks.parquet`` as pandas writes LeRobot's DataFrame: ``task`` is its index.

    LeRobot reads it with ``pandas.read_parquet`` and looks tasks up by the
    index, so the pandas metadata that marks ``task`` as the index is written too.
    """
    table = pa.table(
        {
            "task_index": pa.array(range(len(tasks)), pa.int64()),
            "task": pa.array(tasks, pa.string()),
        }
    )
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [
            {"name": None, "field_name": None, "pandas_type": "unicode",
             "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}
        ],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
             "numpy_type": "int64", "metadata": None},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
             "numpy_type": "object", "metadata": None},
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }  # fmt: skip
    return table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)})


def _stat_array(values: list[np.ndarray]) -> pa.Array:
    """A column of per-episode statistics: a list per row, nested like the array."""
    arr = np.stack(values)
    flat: pa.Array = pa.array(arr.reshape(-1))
    for size in reversed(arr.shape[1:]):
        flat = pa.ListArray.from_arrays(
            pa.array(np.arange(0, len(flat) + 1, size, dtype=np.int32)), flat
        )
    return flat


def episodes_table(
    rows: Sequence[Mapping[str, Any]], stats: Sequence[Mapping[str, Mapping[str, np.ndarray]]]
) -> pa.Table:
    """``meta/episodes/chunk-000/file-000.parquet``.

    Parameters
    ----------
    rows : one mapping per episode: ``episode_index``, ``tasks``, ``length``,
        ``data/chunk_index``, ``data/file_index``, ``dataset_from_index``,
        ``dataset_to_index``, ``videos/<key>/{chunk_index,file_index,from_timestamp,
        to_timestamp}``, ``meta/episodes/chunk_index``, ``meta/episodes/file_index``
    stats : one mapping per episode of feature -> stat -> array (``stats/<f>/<s>`` columns)
    """
    cols: dict[str, pa.Array] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        if key == "tasks":
            cols[key] = pa.array(values, pa.list_(pa.string()))
        elif key.endswith("_timestamp"):
            cols[key] = pa.array(values, pa.float64())
        else:
            cols[key] = pa.array(values, pa.int64())
    for feat in stats[0]:
        for name in stats[0][feat]:
            cols[f"stats/{feat}/{name}"] = _stat_array([s[feat][name] for s in stats])
    return pa.table(cols)
