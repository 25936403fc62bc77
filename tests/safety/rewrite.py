"""Rewrite an artifact's data and then its manifest consistently: tampering no hash can see."""

from __future__ import annotations

import hashlib
import io
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cutpipe.core.artifacts import _content_hash
from cutpipe.core.npz import npz_bytes


def copy_artifact(src: Path, dest: Path) -> Path:
    shutil.copytree(src, dest)
    return dest


def npz_arrays(file: Path) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(file.read_bytes()), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def rehash(folder: Path, **manifest_changes: Any) -> dict[str, Any]:
    """Recompute ``files`` and ``content_hash`` from the folder's data files (a consistent lie)."""
    m = json.loads((folder / "manifest.json").read_text())
    files = {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.suffix in (".npz", ".parquet")
    }
    m.update(files=files)
    m.update(manifest_changes)
    m["content_hash"] = _content_hash(files, m if "content_hash_covers" in m else None)
    (folder / "manifest.json").write_text(json.dumps(m))
    return m


def set_array(folder: Path, npz: str, name: str, value: Any, index: Any = None) -> None:
    """Replace one array of ``<npz>.npz`` (or one element at ``index``), then rehash."""
    arrays = npz_arrays(folder / f"{npz}.npz")
    if index is None:
        arrays[name] = np.asarray(value)
    else:
        arrays[name] = np.array(arrays[name], copy=True)
        arrays[name][index] = value
    (folder / f"{npz}.npz").write_bytes(npz_bytes(arrays))
    rehash(folder)


def drop_array(folder: Path, npz: str, name: str) -> None:
    arrays = npz_arrays(folder / f"{npz}.npz")
    del arrays[name]
    (folder / f"{npz}.npz").write_bytes(npz_bytes(arrays))
    rehash(folder)


def set_cell(folder: Path, table: str, column: str, row: int, value: float) -> None:
    """Replace one cell of ``<table>.parquet``, then rehash."""
    t = pq.read_table(folder / f"{table}.parquet")
    values = t.column(column).to_pylist()
    values[row] = value
    i = t.column_names.index(column)
    t = t.set_column(i, column, pa.array(values, type=t.schema.field(column).type))
    pq.write_table(t, folder / f"{table}.parquet")
    rehash(folder)
