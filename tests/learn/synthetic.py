"""Perfectly aligned demo sets from the synthetic generator's truth (no rendering).

Every demo of a seed plays one template through its own time warp; resampling
each at the template phases of demo 0's time axis gives an exact alignment.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pyarrow as pa

from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store
from cutpipe.core.frames import continuous_quat_signs, quat_from_matrix
from cutpipe.synth.demos import DemoMotion, DemoParams, demo_motion
from cutpipe.synth.scene import SceneParams, make_scene
from cutpipe.synth.sensors import contact_wrench_flange

COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


def _warp_u(motion: DemoMotion, phi: np.ndarray) -> np.ndarray:
    """Inverse of the demo's time warp: u in [0, 1] showing template phase ``phi``."""
    u = np.linspace(0.0, 1.0, 20001)
    ph = u + motion.a1 * np.sin(2 * np.pi * u) / (2 * np.pi)
    ph = ph + motion.a2 * np.sin(4 * np.pi * u) / (4 * np.pi)
    return np.interp(phi, ph, u)


def aligned_arrays(
    seed: int, n_demos: int, m: int, params: DemoParams | None = None
) -> dict[str, np.ndarray]:
    """Columns of an aligned set (demo, k, t and COLUMNS), L x M rows, demo-major.

    ``params`` (default :class:`DemoParams`) sets the demos' speed profiles
    (``warp_amplitude``, ``speed_jitter``, ``duration_s``) among the rest.
    """
    p = params or DemoParams()
    scene = make_scene(seed, SceneParams())
    motions = [demo_motion(scene, p, seed, i) for i in range(n_demos)]
    ref = motions[0]
    t_ref = np.linspace(0.0, ref.duration_s, m)
    u_ref = np.clip((t_ref - p.pad_s) / ref.motion_s, 0.0, 1.0)
    phi = ref.phase(t_ref)
    cols: dict[str, list[np.ndarray]] = {c: [] for c in ("demo", "k", "t", *COLUMNS)}
    for i, mo in enumerate(motions):
        u = _warp_u(mo, phi)
        u = np.where(u_ref <= 0, 0, np.where(u_ref >= 1, 1, u))
        t = p.pad_s + u * mo.motion_s
        t = np.where(t_ref < p.pad_s, t_ref, t)
        t = np.where(t_ref > p.pad_s + ref.motion_s, t_ref - ref.motion_s + mo.motion_s, t)
        x, R = mo.pose(t)
        q = continuous_quat_signs(quat_from_matrix(R))
        w = contact_wrench_flange(scene, R, mo.contact_force_world(t))
        cols["demo"].append(np.array([f"demo_{i:02d}"] * m))
        cols["k"].append(np.arange(m, dtype=np.int32))
        cols["t"].append(t_ref)
        for j, c in enumerate(("x", "y", "z")):
            cols[c].append(x[:, j])
        for j, c in enumerate(("qw", "qx", "qy", "qz")):
            cols[c].append(q[:, j])
        for j, c in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
            cols[c].append(w[:, j])
    return {c: np.concatenate(v) for c, v in cols.items()}


def write_aligned(
    root: Path,
    arrays: dict[str, np.ndarray],
    *,
    foreign: bool = False,
    calibration_hash: str | None = None,
) -> Artifact:
    """Write ``arrays`` as an ``aligned_set`` artifact.

    ``foreign`` imitates another program: float32 columns, an extra column,
    shuffled rows and columns in another order.
    """
    table = pa.table({c: arrays[c] for c in arrays})
    if foreign:
        rng = np.random.default_rng(1)
        perm = rng.permutation(table.num_rows)
        cols = {c: np.asarray(arrays[c])[perm] for c in reversed(list(arrays))}
        for c in ("x", "y", "z", "fx", "fy", "fz"):
            cols[c] = cols[c].astype(np.float32)
        cols["comment"] = np.array(["from elsewhere"] * table.num_rows)
        table = pa.table(cols)
    key = hashlib.sha256(repr(sorted((k, v.tobytes()) for k, v in arrays.items())).encode())
    inputs = {}
    if calibration_hash is not None:
        inputs["calibration"] = InputRef("calib", calibration_hash)
    store = Store(root)
    if foreign:
        return _write_raw(root, table, key.hexdigest())
    return store.write(
        ArtifactData("aligned_set", {"aligned": table}),
        key=key.hexdigest(),
        params={},
        inputs=inputs,
    )


def _write_raw(root: Path, table: pa.Table, key: str) -> Artifact:
    """Write a table and a hand-made manifest, as another program following the schema would."""
    import json

    import pyarrow.parquet as pq

    from cutpipe.core.artifacts import hash_path, open_artifact

    folder = root / f"foreign-{key[:8]}"
    folder.mkdir(parents=True)
    pq.write_table(table, folder / "aligned.parquet")
    files = {"aligned.parquet": hash_path(folder / "aligned.parquet")}
    manifest = {
        "kind": "aligned_set",
        "schema_version": 1,
        "cutpipe_version": "other-program 0.1",
        "created": "2024-01-01T00:00:00+00:00",
        "key": key,
        "content_hash": hashlib.sha256(  # as schemas/manifest.schema.json describes it
            json.dumps(files, sort_keys=True, separators=(",", ":")).encode()
        ).hexdigest(),
        "params": {},
        "inputs": {},
        "files": files,
        "tables": {},
        "report": {},
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    return open_artifact(folder, "aligned_set")
