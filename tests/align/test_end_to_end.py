"""End to end: generated calibration + demos of one seed → ingest → calibrate → align.

The demos are aligned with the calibration *estimated* from the generated
calibration session (not the truth), then checked against the generator's
truth, the published ``aligned_set`` schema and the store's caching.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import cutpipe.align.run as align_run
from cutpipe.align import run_align
from cutpipe.calibrate.run import run_calibrate
from cutpipe.core.artifacts import Store, open_artifact
from cutpipe.core.config import config_from_dict
from cutpipe.ingest.run import run_ingest
from cutpipe.synth import CalibrationParams, generate_calibration
from tests.align.conftest import FAST, Demos
from tests.align.truth import table_pose_rmse, wrench_rmse

SEED = 11
#: 4 Hz cameras and few poses: enough for hand-eye and gravity, fast to render and detect.
CALIBRATION = CalibrationParams(
    n_poses=10, dwell_s=1.0, move_s=0.6, camera_rate_hz=4.0, wrench_rate_hz=250.0, scale=FAST.scale
)
SCHEMA = json.loads((Path(__file__).parents[2] / "schemas" / "aligned_set.v1.json").read_text())
SCHEMA_COLS = [f["name"] for t in SCHEMA["tables"] if t["name"] == "aligned" for f in t["fields"]]


@pytest.fixture(scope="module")
def pipeline(demos_of: Callable[..., Demos], tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    d = demos_of(SEED, 2, FAST)
    out = tmp_path_factory.mktemp("e2e")
    cal_rec = generate_calibration(out, seed=SEED, params=CALIBRATION, stem="cal")
    truth = json.loads((out / "cal.truth.json").read_text())
    cfg = config_from_dict(
        {"tool": {"T_flange_sensor": truth["T_flange_sensor"]}, "ingest": {"workers": 2}}
    )
    store = Store(out / "store")
    rec, _ = run_ingest(store, cal_rec, cfg)
    cal, _ = run_calibrate(store, rec.path, cfg)
    demos, aligned = run_align(store, [a.path for a in d.artifacts], cal.path, cfg)
    return d, store, cfg, cal, demos, aligned


def _schema_fields(table: str) -> list[tuple[str, str]]:
    (t,) = [t for t in SCHEMA["tables"] if t["name"] == table]
    return [(f["name"], f["dtype"]) for f in t["fields"]]


@pytest.mark.parametrize("table", ["aligned", "paths"])
def test_aligned_set_tables_follow_the_published_schema(pipeline, table) -> None:  # type: ignore[no-untyped-def]
    *_, aligned = pipeline
    written = pq.read_table(aligned.path / f"{table}.parquet")
    assert [(f.name, str(f.type)) for f in written.schema] == [
        (n, "string" if t == "string" else t) for n, t in _schema_fields(table)
    ]
    assert open_artifact(aligned.path, "aligned_set").table(table).num_rows == written.num_rows


def test_aligned_set_has_one_length_and_one_time_axis(pipeline) -> None:  # type: ignore[no-untyped-def]
    _, _, _, _, demos, aligned = pipeline
    art = open_artifact(aligned.path, "aligned_set")
    tab = {c: np.asarray(art.table("aligned").column(c).to_pylist()) for c in SCHEMA_COLS}
    M = aligned.report["M"]
    names = [a.report["name"] for a in demos]
    assert len(tab["demo"]) == len(demos) * M
    assert list(dict.fromkeys(tab["demo"].tolist())) == names
    ref = next(a for a in demos if a.report["name"] == aligned.report["reference"])
    t_ref = ref.table("demo").column("t").to_numpy()
    for name in names:
        m = tab["demo"] == name
        np.testing.assert_array_equal(tab["k"][m], np.arange(M))
        np.testing.assert_array_equal(tab["t"][m], t_ref)
        q = np.column_stack([tab[c][m] for c in ("qw", "qx", "qy", "qz")])
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    paths = art.table("paths")
    demo_col = np.asarray(paths.column("demo").to_pylist())
    for a in demos:
        m = demo_col == a.report["name"]
        p = np.column_stack([paths.column(c).to_numpy()[m] for c in ("i", "j")])
        n = a.table("demo").num_rows
        assert tuple(p[0]) == (0, 0) and tuple(p[-1]) == (M - 1, n - 1)
        assert np.all(np.diff(p, axis=0) >= 0)


def test_align_rerun_is_skipped_and_a_recompute_is_byte_identical(  # type: ignore[no-untyped-def]
    pipeline, tmp_path, monkeypatch
) -> None:
    d, store, cfg, cal, demos, aligned = pipeline
    hashes = [a.content_hash for a in (*demos, aligned)]
    files = {a.path: {p.name: p.read_bytes() for p in a.path.iterdir()} for a in (*demos, aligned)}
    with monkeypatch.context() as m:

        def fail(*_: object) -> None:
            raise AssertionError("recomputed although the store has it")

        m.setattr(align_run, "align_demo", fail)
        m.setattr(align_run, "align_set", fail)
        again, again_set = run_align(store, [a.path for a in d.artifacts], cal.path, cfg)
    assert [a.path for a in (*again, again_set)] == list(files)
    for a in (*again, again_set):
        assert {p.name: p.read_bytes() for p in a.path.iterdir()} == files[a.path]
    # Computed afresh in another store: the same bytes.
    fresh, fresh_set = run_align(Store(tmp_path), [a.path for a in d.artifacts], cal.path, cfg)
    assert [a.content_hash for a in (*fresh, fresh_set)] == hashes


@pytest.mark.parametrize("k", [0, 1])
def test_fused_pose_with_the_estimated_calibration_meets_the_target(pipeline, k) -> None:  # type: ignore[no-untyped-def]
    d, *_, demos, _ = pipeline
    pos_mm, rot_deg = table_pose_rmse(demos[k].table("demo"), d.recordings[k])
    assert pos_mm <= 0.3
    assert rot_deg <= 0.1


@pytest.mark.parametrize("k", [0, 1])
def test_wrench_with_the_estimated_calibration_meets_the_target(pipeline, k) -> None:  # type: ignore[no-untyped-def]
    d, *_, demos, _ = pipeline
    force_n, torque_nm = wrench_rmse(demos[k].table("demo"), d.recordings[k])
    assert force_n <= 0.1
    assert torque_nm <= 0.01
