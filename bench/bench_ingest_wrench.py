"""Throughput of wrench ingest: cutpipe against a bare rosbags loop.

Writes a 60 s, 1 kHz ``geometry_msgs/msg/WrenchStamped`` topic into a
standalone MCAP (zstd chunks, as ``ros2 bag record`` and Foxglove write them)
and into ROS 2 bags (sqlite3 and mcap storage), then measures messages per
second of

(a) the bare ``AnyReader`` raw byte loop (the floor: no decoding at all),
(b) cutpipe: ``raw_messages`` + ``decode_wrench`` + a Parquet file (pyarrow),
(c) the naive path: ``AnyReader`` + ``deserialize`` per message + Parquet,

and prints the ratios (b)/(a) and (c)/(a). Best of ``--repeat`` runs.

Run: ``.venv/bin/python bench/bench_ingest_wrench.py [--seconds 60] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from mcap.writer import CompressionType, Writer
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import Stores, get_typestore

from cutpipe.ingest.containers import open_recording
from cutpipe.ingest.decode import WRENCH_COLUMNS, decode_wrench

TOPIC = "/ft_sensor/wrench"
TYPE = "geometry_msgs/msg/WrenchStamped"
STORE = get_typestore(Stores.ROS2_HUMBLE)


def serialized_wrenches(n: int) -> list[tuple[int, bytes]]:
    T = STORE.types
    rng = np.random.default_rng(0)
    vals = rng.normal(size=(n, 6))
    out = []
    for i in range(n):
        t = 1_700_000_000_000_000_000 + i * 1_000_000
        msg = T[TYPE](
            T["std_msgs/msg/Header"](
                T["builtin_interfaces/msg/Time"](t // 10**9, t % 10**9), "ft_sensor"
            ),
            T["geometry_msgs/msg/Wrench"](
                T["geometry_msgs/msg/Vector3"](*vals[i, :3]),
                T["geometry_msgs/msg/Vector3"](*vals[i, 3:]),
            ),
        )
        out.append((t, bytes(STORE.serialize_cdr(msg, TYPE))))
    return out


def write_mcap(path: Path, rows: list[tuple[int, bytes]]) -> Path:
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="bench")
        text = STORE.generate_msgdef(TYPE, ros_version=2)[0]
        channel = w.register_channel(
            TOPIC, "cdr", w.register_schema(TYPE, "ros2msg", text.encode())
        )
        for t, raw in rows:
            w.add_message(channel, t, raw, t)
        w.finish()
    return path


def write_bag2(path: Path, rows: list[tuple[int, bytes]], plugin: StoragePlugin) -> Path:
    with Bag2Writer(path, version=9, storage_plugin=plugin) as w:
        conn = w.add_connection(TOPIC, TYPE, typestore=STORE)
        for t, raw in rows:
            w.write(conn, t, raw)
    return path


def bare_loop(path: Path, out: Path) -> int:
    n = 0
    with AnyReader([path], default_typestore=STORE) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        for _c, _t, _raw in reader.messages(connections=conns):
            n += 1
    return n


def write_parquet(out: Path, t_ns: Any, values: Any) -> None:
    cols = {"t_ns": pa.array(t_ns, pa.int64())}
    cols.update({name: pa.array(values[:, i]) for i, name in enumerate(WRENCH_COLUMNS)})
    # Dictionary encoding of float columns is pyarrow's default and costs ~4x the write.
    pq.write_table(pa.table(cols), out, use_dictionary=False)


def cutpipe_path(path: Path, out: Path) -> int:
    with open_recording(path) as rec:
        raws = [raw for _, _, raw in rec.raw_messages([TOPIC])]
        cols = decode_wrench(raws, rec.topics[TOPIC].encoding, topic=TOPIC, path=rec.name)
    write_parquet(out, cols.t_ns, cols.values)
    return len(cols.t_ns)


def naive_path(path: Path, out: Path) -> int:
    t_ns, values = [], []
    with AnyReader([path], default_typestore=STORE) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        for c, _t, raw in reader.messages(connections=conns):
            m: Any = reader.deserialize(raw, c.msgtype)
            t_ns.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            f, q = m.wrench.force, m.wrench.torque
            values.append((f.x, f.y, f.z, q.x, q.y, q.z))
    write_parquet(out, np.array(t_ns), np.array(values))
    return len(t_ns)


def breakdown(path: Path, out: Path, repeat: int) -> str:
    """Seconds spent in each step of (b), best of ``repeat``."""
    best = [float("inf")] * 4
    for _ in range(repeat):
        t = [time.perf_counter()]
        with open_recording(path) as rec:
            t.append(time.perf_counter())
            raws = [raw for _, _, raw in rec.raw_messages([TOPIC])]
            t.append(time.perf_counter())
            cols = decode_wrench(raws, rec.topics[TOPIC].encoding, topic=TOPIC, path=rec.name)
            t.append(time.perf_counter())
        write_parquet(out, cols.t_ns, cols.values)
        t.append(time.perf_counter())
        best = [min(b, t[i + 1] - t[i]) for i, b in enumerate(best)]
    names = ("open", "raw_messages", "decode_wrench", "parquet")
    return ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in zip(names, best, strict=True))


def rate(fn: Callable[[Path, Path], int], path: Path, out: Path, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        n = fn(path, out)
        best = min(best, time.perf_counter() - t0)
    return n / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    n = int(args.seconds * 1000)
    rows = serialized_wrenches(n)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        files = {
            "mcap": write_mcap(d / "wrench.mcap", rows),
            "bag2 sqlite3": write_bag2(d / "bag_sqlite3", rows, StoragePlugin.SQLITE3),
            "bag2 mcap": write_bag2(d / "bag_mcap", rows, StoragePlugin.MCAP),
        }
        print(f"{n} WrenchStamped messages ({args.seconds:g} s at 1 kHz), best of {args.repeat}")
        head = ("container", "(a) bare", "(b) cutpipe", "(c) naive", "b/a", "c/a")
        print(
            f"{head[0]:<14}"
            + "".join(f"{h:>{w}}" for h, w in zip(head[1:], (12, 14, 12, 7, 7), strict=True))
        )
        for name, path in files.items():
            a = rate(bare_loop, path, d / "a.parquet", args.repeat)
            b = rate(cutpipe_path, path, d / "b.parquet", args.repeat)
            c = rate(naive_path, path, d / "c.parquet", args.repeat)
            assert pq.read_table(d / "b.parquet").equals(pq.read_table(d / "c.parquet"))
            print(f"{name:<14}{a:>12,.0f}{b:>14,.0f}{c:>12,.0f}{b / a:>7.2f}{c / a:>7.2f}")
            print(f"{'':<14}(b) = {breakdown(path, d / 'b.parquet', args.repeat)}")


if __name__ == "__main__":
    main()
