"""A generated demo re-written by another tool: its messages decoded and written anew.

The recording the generator wrote (MCAP, ROS 2 CDR) is read with
``mcap``'s reader and the ``mcap_ros2`` decoder and every message written again with the writers of
:mod:`tests.ingest.foreign_writers` (rosbags, mcap_ros1, mcap_ros2), keeping
its topic, type, header and log time, so that ingest and align see the same
data in another container, written by another program.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from tests.ingest.foreign_writers import SUFFIX, write_foreign

WRENCH_TOPIC = "/ft_sensor/wrench"


def _plain(obj: Any) -> Any:
    """A decoded ``mcap_ros2`` message as nested dicts (ROS 2 field names)."""
    if hasattr(obj, "__slots__"):
        return {s: _plain(getattr(obj, s)) for s in obj.__slots__}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def _spec(topic: str, typ: str, log_ns: int, msg: Any, wrench_frame_id: str | None) -> dict:  # type: ignore[type-arg]
    fields = _plain(msg)
    header = fields.pop("header")
    stamp_ns = int(header["stamp"]["sec"]) * 1_000_000_000 + int(header["stamp"]["nanosec"])
    frame_id = header["frame_id"]
    if topic == WRENCH_TOPIC and wrench_frame_id is not None:
        frame_id = wrench_frame_id
    spec = {"topic": topic, "type": typ, "stamp_ns": stamp_ns, "log_ns": log_ns,
            "frame_id": frame_id}  # fmt: skip
    if "wrench" in fields:
        w = fields.pop("wrench")
        spec["force"] = tuple(w["force"][c] for c in "xyz")
        spec["torque"] = tuple(w["torque"][c] for c in "xyz")
    return {**spec, **fields}


def rewrite_demo(source: Path, out_dir: Path, fmt: str, wrench_frame_id: str | None = None) -> Path:
    """``source`` (an MCAP of the generator) re-written in container ``fmt``.

    Parameters
    ----------
    source : Path
    out_dir : Path
        The new recording is ``out_dir / <stem>_<fmt><suffix>``.
    fmt : str
        One of :data:`tests.ingest.foreign_writers.FORMATS`.
    wrench_frame_id : str, optional
        Replace the ``frame_id`` of every wrench message.
    """
    with source.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [
            _spec(channel.topic, schema.name, message.log_time, msg, wrench_frame_id)
            for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True)
        ]
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{source.stem}_{fmt.replace('-', '_')}"
    return write_foreign(out_dir / f"{stem}{SUFFIX[fmt]}", fmt, msgs)
