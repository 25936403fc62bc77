"""One reader over every recording container of the data contract.

docs/contract.md accepts MCAP files with ROS 2 (``cdr``) or ROS 1 (``ros1``) message
encoding, ROS 1 ``.bag`` files and ROS 2 bag directories (sqlite3 or mcap
storage, with a ``metadata.yaml``). :func:`open_recording` picks the reader:

- a standalone ``.mcap`` is read with the ``mcap`` library (rosbags would
  misread ros1-encoded MCAP); types come from the schema names, ROS 1 names
  ``pkg/Type`` are normalised to ``pkg/msg/Type``;
- ``.bag`` files and bag directories are read with ``rosbags``.

Every failure of the container itself (missing, empty, foreign bytes,
truncated, corrupt, also when found only mid-iteration) is an
:class:`~cutpipe.core.errors.IngestError` with one line naming the file.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader

from cutpipe.core.errors import IngestError, library_reason
from cutpipe.ingest.mcap_recording import McapRecording
from cutpipe.ingest.recording import (
    Encoding,
    Raw,
    Recording,
    TopicInfo,
    default_typestore,
    normalize_msgtype,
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
    """ROS 1 bags and ROS 2 bag directories, through ``rosbags.highlevel.AnyReader``."""

    def __init__(self, path: Path, encoding: Encoding) -> None:
        super().__init__(path)
        self._kind = "ROS 1 bag" if encoding == "ros1" else "ROS 2 bag"
        default = default_typestore(encoding)
        try:
            self._reader = AnyReader([path], default_typestore=default)
            self._reader.open()
        except Exception as err:  # AnyReaderError, ReaderError, sqlite3, yaml, zstd, ...
            why = library_reason(err)
            if why.startswith("YAML: ") and path.is_dir():
                raise IngestError(
                    f"{path / 'metadata.yaml'}: not valid YAML ({why[6:]}); "
                    "rewrite it with ros2 bag reindex"
                ) from err
            raise IngestError(f"{self.name}: not a readable {self._kind} ({why})") from err
        for topic, info in self._reader.topics.items():
            if info.msgtype is None:
                self._refused[topic] = "connections of different message types"
                continue
            self.topics[topic] = TopicInfo(topic, info.msgtype, encoding, info.msgcount)
            known = info.msgtype in self._reader.typestore.types
            self._stores[topic] = self._reader.typestore if known else default

    def close(self) -> None:
        self._reader.close()

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Raw]]:
        self._check_topics(topics)
        conns = [c for c in self._reader.connections if c.topic in topics]
        if not conns:
            return
        try:
            for conn, log_time, raw in self._reader.messages(connections=conns):
                yield conn.topic, log_time, raw
        except Exception as err:  # rosbags, sqlite3, zstd, lz4, bz2, struct errors
            raise IngestError(
                f"{self.name}: truncated or corrupt {self._kind} ({library_reason(err)})"
            ) from err
