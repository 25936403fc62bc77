"""Standalone MCAP files, read with the ``mcap`` library.

ROS 2 (``cdr``) and ROS 1 (``ros1``) message encodings are both read here:
rosbags' own MCAP reader would take ros1-encoded channels for CDR. Message
types come from the schema names (ROS 1 ``pkg/Type`` becomes ``pkg/msg/Type``),
the typestore of each topic from its embedded schema. A topic whose schema
cannot be parsed (a ROS 2 service event's ``---``, any definition rosbags
cannot read) is listed in ``refused`` as not readable and never read. A file
without footer or summary is read through, and one whose summary does not
repeat its channels or schemas (legal) takes them from the data section; if it
is cut short, its complete CRC-valid chunks are recovered
(:mod:`cutpipe.ingest.mcap_recover`) and the loss is reported.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from operator import attrgetter, itemgetter
from pathlib import Path
from typing import IO

from mcap.data_stream import ReadDataStream
from mcap.reader import McapReader, NonSeekingReader, make_reader
from mcap.records import Channel, Chunk, ChunkIndex, Message
from mcap.stream_reader import breakup_chunk
from mcap.summary import Summary

from cutpipe.core.errors import IngestError, library_reason
from cutpipe.ingest.mcap_recover import recover
from cutpipe.ingest.recording import (
    Encoding,
    Raw,
    Recording,
    TopicInfo,
    normalize_msgtype,
    typestore_from_definition,
)

__all__ = ["McapRecording"]

_MAGIC = b"\x89MCAP0\r\n"


class McapRecording(Recording):
    """Standalone MCAP files, through the ``mcap`` library."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self._file: IO[bytes] = path.open("rb")
        try:
            summary, counts, self._indexed = self._open()
        except IngestError:
            self._file.close()
            raise
        except Exception as err:  # EndOfFile, RecordLengthLimitExceeded, struct.error, zstd, ...
            self._file.close()
            why = library_reason(err)
            msg = f"{self.name}: truncated or corrupt MCAP, no readable footer/summary ({why})"
            raise IngestError(msg) from err
        self._summary = summary
        self._describe(summary, counts)

    def _open(self) -> tuple[Summary, dict[int, int], bool]:
        """The summary (read, scanned or recovered), message counts, and whether it is indexed."""
        if self._file.read(len(_MAGIC)) != _MAGIC:
            raise IngestError(f"{self.name}: not an MCAP file (invalid magic bytes)")
        self._file.seek(0)
        self._reader: McapReader = make_reader(self._file, validate_crcs=True)
        try:
            summary = self._reader.get_summary()
        except Exception:  # no readable footer or summary: a recorder that was cut short
            summary = None
        if summary is not None and summary.chunk_indexes:
            if self._unlisted(summary):
                # The summary need not repeat the channels: take them from the data section.
                scanned, counts = self._scan()
                summary.channels.update(scanned.channels)
                summary.schemas.update(scanned.schemas)
                return summary, counts, True
            return summary, self._counts(summary), True
        try:
            scanned, counts = self._scan()
            return scanned, counts, False
        except Exception:  # incomplete: keep what is complete and intact
            pass
        size = self.path.stat().st_size
        recovered, counts, recovery = recover(self._file, size)
        if not recovered.chunk_indexes:
            raise IngestError(
                f"{self.name}: truncated or corrupt MCAP with no complete chunk to recover "
                f"({recovery.chunks_lost} damaged, {size} bytes)"
            )
        self.recovery = recovery.as_dict()
        self.warnings.append(f"{self.name}: {recovery.describe()}")
        return recovered, counts, True

    def close(self) -> None:
        self._file.close()

    @staticmethod
    def _unlisted(summary: Summary) -> bool:
        """Whether the chunks hold channels (or their schemas) the summary does not list."""
        ids = {c for index in summary.chunk_indexes for c in index.message_index_offsets}
        if not summary.channels or not ids <= summary.channels.keys():
            return True
        return any(
            c.schema_id and c.schema_id not in summary.schemas for c in summary.channels.values()
        )

    def _scan(self) -> tuple[Summary, dict[int, int]]:
        """Channels, schemas and counts from the data section, by reading it through."""
        summary, counts = Summary(), dict[int, int]()
        self._file.seek(0)
        reader = NonSeekingReader(self._file, validate_crcs=True)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            summary.channels[channel.id] = channel
            if schema is not None:
                summary.schemas[schema.id] = schema
            counts[message.channel_id] = counts.get(message.channel_id, 0) + 1
        return summary, counts

    def _counts(self, summary: Summary) -> dict[int, int]:
        if summary.statistics is not None:
            return dict(summary.statistics.channel_message_counts)
        counts: dict[int, int] = {}
        for _, channel, _ in self._reader.iter_messages(log_time_order=False):
            counts[channel.id] = counts.get(channel.id, 0) + 1
        return counts

    def _describe(self, summary: Summary, counts: dict[int, int]) -> None:
        by_topic: dict[str, list[Channel]] = {}
        for channel in summary.channels.values():
            by_topic.setdefault(channel.topic, []).append(channel)
        for topic, channels in sorted(by_topic.items()):
            schemas = [summary.schemas.get(c.schema_id) for c in channels]
            types = {normalize_msgtype(s.name) if s else "" for s in schemas}
            encodings = {c.message_encoding for c in channels}
            if len(types) != 1 or len(encodings) != 1:
                self._refused[topic] = f"channels of different types {sorted(types | encodings)}"
                continue
            msgtype, encoding = types.pop(), encodings.pop()
            if encoding not in ("cdr", "ros1"):
                self._refused[topic] = (
                    f"unsupported message encoding {encoding!r} (accepted: cdr, ros1)"
                )
                continue
            if not msgtype:
                self._refused[topic] = "channel without schema, message type unknown"
                continue
            enc: Encoding = "cdr" if encoding == "cdr" else "ros1"
            count = sum(counts.get(c.id, 0) for c in channels)
            if (schema := schemas[0]) is not None and schema.data:
                try:
                    self._stores[topic] = typestore_from_definition(
                        schema.encoding == "ros2idl", schema.data.decode(), msgtype
                    )
                except Exception as err:  # TypesysError, UnicodeDecodeError, ValueError
                    self._refused[topic] = (
                        f"not readable ({schema.encoding} definition of {msgtype}: "
                        f"{library_reason(err)})"
                    )
                    continue
            self.topics[topic] = TopicInfo(topic, msgtype, enc, count)

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Raw]]:
        self._check_topics(topics)
        wanted = {c.id: c.topic for c in self._summary.channels.values() if c.topic in topics}
        if not wanted:
            return
        try:
            if self._indexed:
                yield from self._iter_indexed(wanted)
            else:
                self._file.seek(0)
                for _, channel, message in NonSeekingReader(self._file).iter_messages(
                    topics=list(topics), log_time_order=True
                ):
                    yield channel.topic, message.log_time, message.data
        except Exception as err:  # EndOfFile, CRCValidationError, zstd, lz4, ...
            raise IngestError(
                f"{self.name}: truncated or corrupt MCAP ({library_reason(err)})"
            ) from err

    def _iter_indexed(self, wanted: dict[int, str]) -> Iterator[tuple[str, int, Raw]]:
        """Log-time order without a per-message heap.

        The library's ``iter_messages(log_time_order=True)`` pushes every message
        through a heap of Python objects, which costs about 2/3 of the read time.
        Chunks whose time ranges do not overlap are already in order, so chunks are
        grouped by overlap and each group is sorted once (stable: ties keep file
        order, as in the library).
        """
        chunks = [
            c
            for c in self._summary.chunk_indexes
            if not c.message_index_offsets or not wanted.keys().isdisjoint(c.message_index_offsets)
        ]
        chunks.sort(key=attrgetter("message_start_time", "chunk_start_offset"))
        group: list[ChunkIndex] = []
        end = 0
        for index in chunks:
            if group and index.message_start_time > end:
                yield from self._rows(group, wanted)
                group = []
            end = max(end, index.message_end_time) if group else index.message_end_time
            group.append(index)
        if group:
            yield from self._rows(group, wanted)

    def _rows(self, group: list[ChunkIndex], wanted: dict[int, str]) -> list[tuple[str, int, Raw]]:
        rows: list[tuple[str, int, Raw]] = []
        for index in sorted(group, key=attrgetter("chunk_start_offset")):
            self._file.seek(index.chunk_start_offset + 1 + 8)  # opcode and length, as mcap does
            chunk = Chunk.read(ReadDataStream(self._file))
            for record in breakup_chunk(chunk, validate_crc=True):
                if type(record) is Message and (topic := wanted.get(record.channel_id)):
                    rows.append((topic, record.log_time, record.data))
        rows.sort(key=itemgetter(1))
        return rows
