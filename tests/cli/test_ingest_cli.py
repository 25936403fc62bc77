"""`cutpipe ingest` through the CLI: every container, and every bad input of the issue.

Recordings here are written by other tools (tests/ingest/foreign_writers.py),
as a lab's recorder following docs/contract.md would write them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.ingest.foreign_writers import (
    FORMATS,
    SUFFIX,
    camera_info,
    compressed_image,
    joint_state,
    pose,
    string,
    wrench,
    write_foreign,
)

MS = 1_000_000


def good_messages(n: int = 50) -> list[dict]:
    msgs = [wrench(i * MS, force=(i, 0.5, -1.0), torque=(0.01 * i, 0, 0)) for i in range(n)]
    msgs += [
        pose(i * 10 * MS, position=(0.1 * i, 0, 0.3), quat_xyzw=(0, 0, 0, 1))
        for i in range(n // 10)
    ]
    msgs += [joint_state(i * 10 * MS) for i in range(n // 10)]
    msgs += [camera_info(0), compressed_image(5 * MS), compressed_image(38 * MS)]
    return sorted(msgs, key=lambda m: m["stamp_ns"])


def snapshot(store: Path) -> dict[str, bytes]:
    """Every file of the store's artifacts (the per-key lock files aside)."""
    files = (p for p in sorted(store.rglob("*")) if p.is_file())
    return {
        str(p.relative_to(store)): p.read_bytes()
        for p in files
        if p.relative_to(store).parts[0] != ".locks"
    }


@pytest.fixture
def store_with_earlier(tmp_path, cli):
    """A store that already holds one good artifact."""
    rec = write_foreign(tmp_path / "good.mcap", "mcap-ros2", good_messages())
    store = tmp_path / "store"
    r = cli("ingest", rec, "--out", store, "-q")
    assert r.code == 0, r.err
    return store, snapshot(store)


@pytest.mark.parametrize("fmt", FORMATS)
def test_ingest_reads_every_container_one_row_per_message(cli, tmp_path, fmt):
    msgs = good_messages()
    rec = write_foreign(tmp_path / f"rec{SUFFIX[fmt]}", fmt, msgs)
    r = cli("ingest", rec, "--out", tmp_path / "store", "-q")
    assert r.code == 0, r.err
    art = Path(r.out.strip().splitlines()[-1])
    assert art.parent == tmp_path / "store" and art.name.startswith("recording-")
    w = pq.read_table(art / "wrench.parquet")
    assert w.num_rows == 50 and w.column("fx").to_pylist() == [float(i) for i in range(50)]
    assert w.column("t_ns").to_pylist() == [i * MS for i in range(50)]
    assert pq.read_table(art / "flange_pose.parquet").num_rows == 5
    assert pq.read_table(art / "joint_states.parquet").num_rows == 5
    obs = pq.read_table(art / "marker_observations.parquet")
    assert obs.num_rows == 2 and obs.column("status").to_pylist() == ["undecodable"] * 2
    report = json.loads((art / "manifest.json").read_text())["report"]
    assert report["cameras"]["cam1"]["undecodable"] == 2


def test_rerun_of_the_same_recording_is_skipped(cli, tmp_path):
    rec = write_foreign(tmp_path / "r.mcap", "mcap-ros2", good_messages())
    first = cli("ingest", rec, "--out", tmp_path / "s", "-q")
    again = cli("ingest", rec, "--out", tmp_path / "s", "-q")
    assert first.out.splitlines()[-1] == again.out.splitlines()[-1]
    assert "reused" in again.out and "wrote" in first.out


def test_json_output_for_scripts(cli, tmp_path):
    rec = write_foreign(tmp_path / "r.bag", "bag1", good_messages())
    r = cli("ingest", rec, "--out", tmp_path / "s", "-q", "--json")
    doc = json.loads(r.out)
    assert Path(doc["path"]).is_dir() and doc["report"]["wrench"]["samples"] == 50


def test_out_of_order_and_duplicate_stamps_are_sorted_dropped_and_counted(cli, tmp_path):
    stamps = (0, 1, 3, 2, 4, 4, 6, 5, 7)  # two swapped pairs, one exact duplicate
    msgs = [wrench(t * MS, force=(t, 0, 0), log_ns=i * MS) for i, t in enumerate(stamps)]
    msgs += [pose(t * MS, position=(t, 0, 0), log_ns=i * MS) for i, t in enumerate(stamps)]
    rec = write_foreign(tmp_path / "r.mcap", "mcap-ros2", msgs)
    r = cli("ingest", rec, "--out", tmp_path / "s", "-q", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    art = Path(doc["path"])
    for table in ("wrench", "flange_pose"):
        t = pq.read_table(art / f"{table}.parquet")
        assert t.column("t_ns").to_pylist() == [i * MS for i in range(8)]
        col = "fx" if table == "wrench" else "x"
        assert t.column(col).to_pylist() == [float(i) for i in range(8)]
    timing = doc["report"]["timing"]
    for topic in ("/ft_sensor/wrench", "/robot/flange_pose"):
        assert timing[topic] == {"out_of_order": 2, "duplicates": 1}
    assert any("2 samples out of stamp order" in w for w in doc["report"]["warnings"])


def bad_case(tmp_path: Path, name: str) -> tuple[Path, list[str], str | None]:
    """(recording, words the error must contain, config text or None)."""
    mcap = tmp_path / f"{name}.mcap"
    if name == "truncated":
        full = write_foreign(tmp_path / "full.mcap", "mcap-ros2", good_messages(400))
        # cut inside its one chunk: nothing complete to recover (see tests/safety)
        mcap.write_bytes(full.read_bytes()[: full.stat().st_size // 8])
        return mcap, [mcap.name], None
    if name == "random":
        mcap.write_bytes(bytes(range(256)) * 40)
        return mcap, [mcap.name], None
    if name == "empty":
        mcap.write_bytes(b"")
        return mcap, [mcap.name, "empty"], None
    if name == "extension":
        txt = tmp_path / "rec.txt"
        txt.write_text("hello")
        return txt, ["rec.txt", ".mcap"], None
    if name == "missing_topic":
        write_foreign(mcap, "mcap-ros2", [pose(i * MS) for i in range(3)])
        return mcap, [mcap.name, "/ft_sensor/wrench"], '[ingest]\nrequire = ["wrench"]\n'
    if name == "wrong_type":
        write_foreign(
            mcap, "mcap-ros2", [string("/ft_sensor/wrench", "x", i * MS) for i in range(3)]
        )
        return (
            mcap,
            ["/ft_sensor/wrench", "geometry_msgs/msg/WrenchStamped", "std_msgs/msg/String"],
            None,
        )
    if name in ("nan", "inf"):
        bad = math.nan if name == "nan" else math.inf
        msgs = [wrench(i * MS, force=(0, bad if i == 7 else 0, 0)) for i in range(20)]
        write_foreign(mcap, "mcap-ros2", msgs)
        return mcap, [mcap.name, "/ft_sensor/wrench", "fy"], None
    if name == "conflicting_stamps":
        msgs = [wrench(t * MS, force=(i, 0, 0)) for i, t in enumerate((0, 1, 2, 2, 3))]
        write_foreign(mcap, "mcap-ros2", msgs)
        return mcap, [mcap.name, "/ft_sensor/wrench", "samples 2 and 3", "same header stamp"], None
    if name == "no_camera_info":
        write_foreign(mcap, "mcap-ros2", [wrench(0), compressed_image(MS)])
        return mcap, [mcap.name, "/cam1/camera_info"], None
    raise AssertionError(name)


BAD = [
    "truncated",
    "random",
    "empty",
    "extension",
    "missing_topic",
    "wrong_type",
    "nan",
    "inf",
    "conflicting_stamps",
    "no_camera_info",
]


@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_one_line_exit_1_and_the_store_is_untouched(
    cli, tmp_path, store_with_earlier, case
):
    store, before = store_with_earlier
    rec, words, cfg_text = bad_case(tmp_path, case)
    args = ["ingest", rec, "--out", store, "-q"]
    if cfg_text is not None:
        cfg = tmp_path / "cfg.toml"
        cfg.write_text(cfg_text)
        args += ["--config", cfg]
    r = cli(*args)
    assert r.code == 1, (r.out, r.err)
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.err
    assert "Traceback" not in r.err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert snapshot(store) == before  # no partial artifact, the earlier one intact
