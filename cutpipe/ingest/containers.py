"""One reader over every recording container of the data contract.

docs/contract.md accepts MCAP files with ROS 2 (``cdr``) or ROS 1 (``ros1``) message
encoding, ROS 1 ``.bag`` files and ROS 2 bag directories (sqlite3 or mcap
storage, with a ``metadata.yaml``). :func:`open_recording` picks the reader:

- a standalone ``.mcap`` is read with the ``mcap`` library (rosbags would
  misread ros1-encoded MCAP); types come from the schema names, ROS 1 names
  ``pkg/Type`` are normalised to ``pkg/msg/Type``;
- ``.bag`` files and bag directories are read with ``rosbags``' readers
  (``rosbags.rosbag1.Reader``, ``rosbags.rosbag2.Reader``), each topic with the
  typestore of its own embedded definition (or ROS 2 Humble / ROS 1 Noetic's
  where the bag has none).

A topic whose definition cannot be parsed (a ROS 2 service event's or an
action's, any definition rosbags cannot read) or that mixes types is listed in
``Recording.refused`` and never read: only the topics asked for must parse.

Every failure of the container itself (missing, empty, foreign bytes,
truncated, corrupt, also when found only mid-iteration) is an
:class:`~cutpipe.core.errors.IngestError` with one line naming the file.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from itertools import groupby
from pathlib import Path

from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.rosbag1 import Reader as Rosbag1Reader
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosbags.typesys.store import Typestore

from cutpipe.core.errors import IngestError, library_reason
from cutpipe.ingest.mcap_recording import McapRecording
from cutpipe.ingest.recording import (
    Encoding,
    Raw,
    Recording,
    TopicInfo,
    default_typestore,
    normalize_msgtype,
    typestore_from_definition,
)

__all__ = [
    "ACCEPTED",
    "Encoding",
    "Raw",
    "Recording",
    "TopicInfo",
    "default_typestore",
    "normalize_msgtype",
    "open_recording",
]

#: What :func:`open_recording` accepts, for error messages.
ACCEPTED = ".mcap, .bag, or a ROS 2 bag directory with metadata.yaml"


def open_recording(path: Path) -> Recording:
    """Open a recording of any container of the data contract.

    Parameters
    ----------
    path : Path
        A ``.mcap`` file, a ROS 1 ``.bag`` file or a ROS 2 bag directory.

    Raises
    ------
    IngestError
        The path is missing, empty, of an unknown kind, or not a readable container.
    """
    path = Path(path)
    if not path.exists():
        raise IngestError(f"{path.name}: no such file or directory ({path})")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            msg = f"{path.name}: directory without metadata.yaml, not a ROS 2 bag"
            msg += f" (accepted: {ACCEPTED})"
            raise IngestError(msg)
        return _RosbagsRecording(path, "cdr")
    if path.suffix not in (".mcap", ".bag"):
        raise IngestError(f"{path.name}: unknown extension {path.suffix!r} (accepted: {ACCEPTED})")
    if path.stat().st_size == 0:
        raise IngestError(f"{path.name}: empty file")
    if path.suffix == ".bag":
        return _RosbagsRecording(path, "ros1")
    return McapRecording(path)


class _RosbagsRecording(Recording):
    """ROS 1 bags and ROS 2 bag directories, through ``rosbags``' readers."""

    def __init__(self, path: Path, encoding: Encoding) -> None:
        super().__init__(path)
        self._kind = "ROS 1 bag" if encoding == "ros1" else "ROS 2 bag"
        try:
            self._reader = Rosbag1Reader(path) if encoding == "ros1" else Rosbag2Reader(path)
            self._reader.open()
        except Exception as err:  # ReaderError, sqlite3, yaml, zstd, ...
            why = library_reason(err)
            if why.startswith("YAML: ") and path.is_dir():
                raise IngestError(
                    f"{path / 'metadata.yaml'}: not valid YAML ({why[6:]}); "
                    "rewrite it with ros2 bag reindex"
                ) from err
            raise IngestError(f"{self.name}: not a readable {self._kind} ({why})") from err
        self._connections: dict[str, list[Connection]] = {}
        conns = sorted(self._reader.connections, key=lambda c: c.topic)
        for topic, group in groupby(conns, key=lambda c: c.topic):
            self._connections[topic] = list(group)
            self._describe(topic, self._connections[topic], encoding)

    def _describe(self, topic: str, conns: list[Connection], encoding: Encoding) -> None:
        """List ``topic`` in ``topics`` with its typestore, or in ``refused`` with the reason."""
        types = {c.msgtype for c in conns}
        if len(types) != 1:
            self._refused[topic] = f"connections of different message types {sorted(types)}"
            return
        msgtype = types.pop()
        store: Typestore | None = None
        defs = [c.msgdef for c in conns if c.msgdef.format != MessageDefinitionFormat.NONE]
        if defs:
            idl = defs[0].format == MessageDefinitionFormat.IDL
            try:
                store = typestore_from_definition(idl, defs[0].data, msgtype)
            except Exception as err:  # TypesysError, ValueError
                fmt = "idl" if idl else "msg"
                self._refused[topic] = (
                    f"not readable ({fmt} definition of {msgtype}: {library_reason(err)})"
                )
                return
        elif msgtype in default_typestore(encoding).types:
            store = default_typestore(encoding)
        else:
            self._refused[topic] = (
                f"not readable (no message definition of {msgtype} in the bag, and not a "
                f"{'ROS 1 Noetic' if encoding == 'ros1' else 'ROS 2 Humble'} type)"
            )
            return
        count = sum(c.msgcount for c in conns)
        self.topics[topic] = TopicInfo(topic, msgtype, encoding, count)
        self._stores[topic] = store

    def close(self) -> None:
        self._reader.close()

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Raw]]:
        self._check_topics(topics)
        conns = [c for t in topics for c in self._connections.get(t, [])]
        if not conns:
            return
        try:
            for conn, log_time, raw in self._reader.messages(connections=conns):
                yield conn.topic, log_time, raw
        except Exception as err:  # rosbags, sqlite3, zstd, lz4, bz2, struct errors
            raise IngestError(
                f"{self.name}: truncated or corrupt {self._kind} ({library_reason(err)})"
            ) from err
