"""An aligned set written by another program, with only kind and schema version in its
manifest, fits, and every command that reads it works on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


def write_foreign_aligned_set(folder: Path, n_demos: int = 3, m: int = 120) -> Path:
    """A smooth cut along y with a press in z; float32 columns, an extra column, shuffled rows."""
    folder.mkdir(parents=True)
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 4.0, m)
    rows = []
    for d in range(n_demos):
        s = t / t[-1]
        y = 0.1 * s + 0.002 * rng.normal() + 0.0005 * np.sin(7 * t + d)
        z = 0.12 - 0.02 * np.sin(np.pi * s) + 0.001 * d
        fz = -5.0 * np.sin(np.pi * s) ** 2 + 0.1 * rng.normal(size=m)
        ang = 0.05 * s
        for k in range(m):
            rows.append(
                {
                    "demo": f"other_{d}",
                    "k": k,
                    "t": t[k],
                    "x": 0.5,
                    "y": y[k],
                    "z": z[k],
                    "qw": np.cos(ang[k] / 2),
                    "qx": np.sin(ang[k] / 2),
                    "qy": 0.0,
                    "qz": 0.0,
                    "fx": 0.0,
                    "fy": -1.0 * s[k],
                    "fz": fz[k],
                    "tx": 0.0,
                    "ty": 0.0,
                    "tz": 0.0,
                    "operator_note": "lab B",
                }
            )
    rng.shuffle(rows)
    table = pa.Table.from_pylist(rows)
    for c in ("x", "y", "z", "fz"):
        table = table.set_column(table.column_names.index(c), c, table.column(c).cast(pa.float32()))
    pq.write_table(table, folder / "aligned.parquet")
    (folder / "manifest.json").write_text(json.dumps({"kind": "aligned_set", "schema_version": 1}))
    return folder


def test_a_minimal_foreign_aligned_set_fits_and_inspects(cli, tmp_path):
    aligned = write_foreign_aligned_set(tmp_path / "theirs")
    r = cli("inspect", aligned, "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["kind"] == "aligned_set" and doc["tables"] == {"aligned": 360}
    assert len(doc["content_hash"]) == 64
    fit = cli("fit", aligned, "--out", tmp_path / "store", "-q", "--components", "4")
    assert fit.code == 0, fit.err
    skill = Path(fit.out.strip().splitlines()[-1])
    s = json.loads(cli("inspect", skill, "--json").out)
    assert s["latent_dim"] >= 1 and s["rollout_rmse_m"] < 1e-3
    assert s["inputs"]["aligned_set"]["content_hash"] == doc["content_hash"]
