"""Calibrate without --config: summary and exit status say what is missing; align what to do."""

from __future__ import annotations

from pathlib import Path

from cutpipe.core.artifacts import Store
from tests.cli.conftest import cli  # noqa: F401  (the in-process CLI fixture)


def test_calibrate_without_config_says_what_to_add_and_align_says_to_rerun(
    cli,  # noqa: F811
    small_pipeline: Path,
    tmp_path: Path,
) -> None:
    root = small_pipeline.parent
    cal_rec = next((root / "calibration").glob("*.mcap"))
    store = tmp_path / "store"
    r = cli("calibrate", cal_rec, "--out", store, "-q")
    assert r.code == 3, r  # partial: not 0
    last = r.err.strip().splitlines()[-1]
    assert last.startswith("partial calibration") and "gravity" in last, last
    assert "[tool] T_flange_sensor" in last and "--config" in last, last
    assert "not calibrated: gravity" in r.out
    cal = Path(r.out.strip().splitlines()[-1])  # the artifact is written, its path printed last
    assert cal.parent == store and cal.name.startswith("calibration-")

    demos = sorted((root / "demos").glob("*.mcap"))
    r = cli(
        "align", *demos, "--calibration", cal, "--out", store, "-q", "-c", root / "cutpipe.toml"
    )
    assert r.code == 1, r
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and len(lines[0]) <= 200, r.err
    assert cal.name in lines[0] and "no gravity part" in lines[0], lines[0]
    assert "rerun cutpipe calibrate" in lines[0] and "[tool] T_flange_sensor" in lines[0], lines[0]
    # refused before any demo was ingested
    assert [p.name.split("-")[0] for p in Store(store).artifact_paths()] == [
        "calibration",
        "recording",
    ]

    r = cli("calibrate", cal_rec, "--out", store, "-q", "--only", "hand-eye")
    assert r.code == 0, r  # asked for one part: nothing is missing
