"""Only the topics cutpipe uses must parse: the others are listed as not readable, never read.

Recordings written here the way rosbag2's own writer writes them: a ROS 2 service
event topic (``*/_service_event``, a ``*_Event`` schema whose ``ros2msg`` text has the
service's ``---`` separator, which rosbags cannot parse) beside the topics of the map;
and an MCAP whose summary does not repeat its channels and schemas (legal; the data
section has them).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from mcap.writer import CompressionType, Writer
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from typer.testing import CliRunner

from cutpipe.cli.main import app
from cutpipe.core.config import Config, config_from_dict
from cutpipe.core.errors import IngestError
from cutpipe.ingest.containers import open_recording
from cutpipe.ingest.stage import ingest_recording
from tests.ingest.foreign_writers import ROS1, ROS2, make_msg, ros_dict, wrench

T0 = 1_700_000_000_000_000_000
WRENCH = "/ft_sensor/wrench"
WRENCH_T = "geometry_msgs/msg/WrenchStamped"
EVENT = "/set_mode/_service_event"
EVENT_T = "std_srvs/srv/SetBool_Event"
#: The definition text of a service (request --- response), as rosbag2 embeds for its events.
EVENT_DEF = "bool data\n---\nbool success\nstring message\n"
N = 5


def _wrench_cdr(k: int) -> bytes:
    return bytes(ROS2.serialize_cdr(make_msg(ROS2, WRENCH_T, ros_dict(wrench(T0 + k))), WRENCH_T))


def _mcap(path: Path, *, repeat: bool = True, event: bool = True) -> Path:
    with path.open("wb") as f:
        w = Writer(
            f, compression=CompressionType.NONE, repeat_channels=repeat, repeat_schemas=repeat
        )
        w.start(profile="ros2")
        sw = w.register_schema(
            WRENCH_T, "ros2msg", ROS2.generate_msgdef(WRENCH_T, ros_version=2)[0].encode()
        )
        cw = w.register_channel(WRENCH, "cdr", sw)
        if event:
            se = w.register_schema(EVENT_T, "ros2msg", EVENT_DEF.encode())
            ce = w.register_channel(EVENT, "cdr", se)
        for k in range(N):
            w.add_message(cw, T0 + k * 1_000_000, _wrench_cdr(k * 1_000_000), T0 + k * 1_000_000)
            if event:
                w.add_message(ce, T0 + k * 1_000_000 + 1, b"\x00\x01\x00\x00", T0)
        w.finish()
    return path


def _bag2(path: Path, plugin: StoragePlugin) -> Path:
    with Bag2Writer(path, version=9, storage_plugin=plugin) as b:
        cw = b.add_connection(WRENCH, WRENCH_T, typestore=ROS2)
        ce = b.add_connection(EVENT, EVENT_T, msgdef=EVENT_DEF, rihs01="RIHS01_" + "0" * 64)
        for k in range(N):
            b.write(cw, T0 + k * 1_000_000, _wrench_cdr(k * 1_000_000))
            b.write(ce, T0 + k * 1_000_000 + 1, b"\x00\x01\x00\x00")
    return path


def _bag1(path: Path) -> Path:
    with Bag1Writer(path) as b:
        cw = b.add_connection(WRENCH, WRENCH_T, typestore=ROS1)
        # ROS 1 has no service events: a message type whose definition has a ``---`` too.
        ce = b.add_connection(EVENT, "my_msgs/msg/SetBool_Event", msgdef=EVENT_DEF, md5sum="0" * 32)
        for k in range(N):
            raw = ROS1.serialize_ros1(make_msg(ROS1, WRENCH_T, ros_dict(wrench(T0 + k))), WRENCH_T)
            b.write(cw, T0 + k * 1_000_000, raw)
            b.write(ce, T0 + k * 1_000_000 + 1, b"\x01")
    return path


WRITERS = {
    "mcap": lambda d: _mcap(d / "cal.mcap"),
    "bag2-mcap": lambda d: _bag2(d / "cal", StoragePlugin.MCAP),
    "bag2-sqlite3": lambda d: _bag2(d / "cal", StoragePlugin.SQLITE3),
    "bag1": lambda d: _bag1(d / "cal.bag"),
}


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_a_service_event_topic_is_listed_not_readable_and_the_others_read(
    tmp_path: Path, fmt: str
) -> None:
    with open_recording(WRITERS[fmt](tmp_path)) as rec:
        assert set(rec.topics) == {WRENCH} and rec.topics[WRENCH].count == N
        assert set(rec.refused) == {EVENT}
        why = rec.refused[EVENT]
        typ = "my_msgs/msg/SetBool_Event" if fmt == "bag1" else EVENT_T
        assert re.match(
            rf"not readable \(\w+ definition of {typ}: message definition does not", why
        )
        assert "'---'" in why and "\n" not in why
        assert len(list(rec.raw_messages([WRENCH]))) == N
        with pytest.raises(IngestError, match=rf"{EVENT} in cal.*: not readable \("):
            list(rec.raw_messages([EVENT]))


@pytest.mark.parametrize("fmt", ["mcap", "bag2-mcap"])
def test_a_recording_with_a_service_event_topic_ingests(tmp_path: Path, fmt: str) -> None:
    data = ingest_recording(WRITERS[fmt](tmp_path), Config())
    assert data.tables["wrench"].num_rows == N
    assert data.report["not_readable"] == [EVENT]


def test_a_role_whose_topic_is_not_readable_is_refused_naming_topic_and_role(
    tmp_path: Path,
) -> None:
    cfg = config_from_dict({"topics": {"wrench": EVENT}})
    with pytest.raises(IngestError, match=rf"^{EVENT} in cal\.mcap: not readable \(") as err:
        ingest_recording(_mcap(tmp_path / "cal.mcap"), cfg)
    assert str(err.value).endswith("; fix [topics] wrench") and len(f"error: {err.value}") <= 200


def test_inspect_lists_the_topic_that_is_not_readable(tmp_path: Path) -> None:
    path = _mcap(tmp_path / "cal.mcap")
    res = CliRunner().invoke(app, ["inspect", str(path), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert list(out["topics"]) == [WRENCH] and list(out["not_readable"]) == [EVENT]
    res = CliRunner().invoke(app, ["inspect", str(path)])
    assert res.exit_code == 0 and f"{EVENT}  not readable" in res.stdout


@pytest.mark.parametrize("event", [False, True])
def test_an_mcap_whose_summary_does_not_repeat_its_channels_is_read(
    tmp_path: Path, event: bool
) -> None:
    path = _mcap(tmp_path / "bare.mcap", repeat=False, event=event)
    with open_recording(path) as rec:
        assert rec.topics[WRENCH].count == N
        assert [t for _, t, _ in rec.raw_messages([WRENCH])] == [
            T0 + k * 1_000_000 for k in range(N)
        ]
        assert set(rec.refused) == ({EVENT} if event else set())
