"""Every artifact kind has a rerun view: the .rrd is written, has a blueprint and the entities."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from cutpipe.core.artifacts import Artifact, ArtifactData, Store
from cutpipe.core.kinds import KINDS
from cutpipe.viz import VIEWS, entity_root, write_rrd

#: Entities every view of a kind must have, below its root.
EXPECTED = {
    "recording": ["/markers/cam1/image/corners", "/markers/cam2/x_cam", "/wrench/force"],
    "calibration_recording": ["/world/flange", "/wrench/torque"],
    "calibration": ["/world/cam1/image", "/world/cam2", "/world/flange_poses", "/residuals"],
    "demo": ["/world/flange", "/world/cam1_estimate", "/position/z/cam2", "/wrench/force"],
    "aligned_set": ["/after/z/", "/before/fz/", "/paths/", "/world/"],
    "skill": ["/fig3_gmm/components", "/fig3_gmm/gmr", "/fig6/fz/reference", "/world/dmp_rollout"],
    "simulation": ["/ivac/fz/0mm", "/position/fz/20mm", "/ivac/track/"],
}


def entities(path: Path) -> list[str]:
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    return sorted(reader.stream().collect().schema().entity_paths())


def test_every_kind_has_a_view() -> None:
    assert set(VIEWS) >= set(KINDS)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_view_writes_an_rrd_with_the_kinds_entities(
    name: str, small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    art = small_store[name]
    rr.set_strict_mode(True)
    result = write_rrd([art], tmp_path / "view.rrd")
    assert result.path.is_file() and result.bytes > 1000
    got = entities(result.path)
    root = entity_root(art)
    for want in EXPECTED[name]:
        assert any(e.startswith(root + want) for e in got), (want, got)
    assert not list(tmp_path.glob(".*tmp"))


def test_view_of_several_artifacts_puts_each_under_its_own_root(
    small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    arts = [small_store[k] for k in ("calibration", "demo", "skill")]
    got = entities(write_rrd(arts, tmp_path / "all.rrd").path)
    for art in arts:
        assert any(e.startswith(entity_root(art) + "/") for e in got)


def _long_demo(store: Store, seconds: float = 60.0, rate_hz: float = 100.0) -> Artifact:
    n = int(seconds * rate_hz)
    t = np.arange(n) / rate_hz
    cols: dict[str, object] = {"t_ns": (t * 1e9).astype(np.int64), "t": t}
    for i, a in enumerate("xyz"):
        cols[a] = 0.1 * np.sin(t + i)
    cols.update(qw=np.ones(n), qx=np.zeros(n), qy=np.zeros(n), qz=np.zeros(n))
    for a in ("fx", "fy", "fz", "tx", "ty", "tz"):
        cols[a] = np.cos(t)
    cols.update(
        cam1=np.ones(n, bool),
        cam2=np.ones(n, bool),
        pos_std_m=np.full(n, 1e-4),
        rot_std_rad=np.full(n, 1e-3),
    )
    cams = {"t_ns": np.repeat(cols["t_ns"][::3], 2), "camera": ["cam1", "cam2"] * len(t[::3])}  # type: ignore[index]
    for a in ("x", "y", "z", "qw", "qx", "qy", "qz"):
        cams[a] = np.repeat(np.asarray(cols[a])[::3], 2)
    data = ArtifactData(
        "demo",
        tables={"demo": pa.table(cols), "camera_poses": pa.table(cams)},
        report={"name": "long"},
    )
    return store.write(data, key="0" * 64, params={}, inputs={})


def test_the_rrd_of_a_60_s_demo_is_written_in_under_a_second(tmp_path: Path) -> None:
    art = _long_demo(Store(tmp_path / "store"))
    result = write_rrd([art], tmp_path / "long.rrd")
    assert sum(result.seconds.values()) < 1.0
