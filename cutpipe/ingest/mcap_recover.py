"""Recover an MCAP file without footer or summary (a recorder that crashed): its complete chunks.

The file is walked record by record from the magic (opcode, uint64 length,
body), as ``mcap recover`` does: schemas and channels are kept, each chunk is
decompressed and checked against its CRC (``breakup_chunk(validate_crc=True)``
of the ``mcap`` library). A chunk that fails is skipped and counted; the walk
stops at the first record that runs past the end of the file (the cut) or at
the data end. The complete chunks are indexed as a summary's chunk indexes
would be, so they are read like those of an intact file.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import IO, Any

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, ChunkIndex, Message, Schema
from mcap.stream_reader import breakup_chunk
from mcap.summary import Summary

__all__ = ["Recovery", "recover"]

_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Recovery:
    """What a recovery kept and lost.

    Attributes
    ----------
    chunks_kept, chunks_lost : complete CRC-valid chunks read; chunks that failed
    messages_kept : messages in the kept chunks
    bytes_total : the file's size, bytes
    bytes_lost : bytes of failed chunks and of the incomplete tail
    truncated : the file ends inside a record (no data end, footer or summary)
    """

    chunks_kept: int
    chunks_lost: int
    messages_kept: int
    bytes_total: int
    bytes_lost: int
    truncated: bool

    def describe(self) -> str:
        """One line for the recording's report and the user."""
        pct = 100.0 * self.bytes_lost / max(self.bytes_total, 1)
        return (
            f"recovered {self.chunks_kept} complete chunks ({self.messages_kept} messages) of a "
            f"{'truncated ' if self.truncated else ''}MCAP without summary; lost "
            f"{self.chunks_lost} damaged chunks and {self.bytes_lost} bytes ({pct:.1f}%)"
        )

    def as_dict(self) -> dict[str, Any]:
        return {**vars(self), "summary": self.describe()}


def recover(file: IO[bytes], size: int) -> tuple[Summary, dict[int, int], Recovery]:
    """Schemas, channels and the chunk indexes of every complete, CRC-valid chunk of a file.

    Parameters
    ----------
    file : the MCAP file, opened for binary reading (seekable)
    size : its size, bytes

    Returns
    -------
    summary : with ``schemas``, ``channels`` and ``chunk_indexes`` of the kept chunks
    counts : messages per channel id in the kept chunks
    recovery : what was kept and lost
    """
    summary, counts = Summary(), dict[int, int]()
    kept = lost = messages = lost_bytes = 0
    file.seek(0)
    if file.read(len(_MAGIC)) != _MAGIC:
        raise ValueError("invalid magic bytes")
    pos, truncated = len(_MAGIC), True
    while pos + 9 <= size:
        file.seek(pos)
        opcode, length = struct.unpack("<BQ", file.read(9))
        end = pos + 9 + length
        if end > size:
            break  # the cut: this record is incomplete
        if opcode in (Opcode.DATA_END, Opcode.FOOTER):
            truncated = False
            break
        body = ReadDataStream(file)
        try:
            if opcode == Opcode.SCHEMA:
                schema = Schema.read(body)
                summary.schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                channel = Channel.read(body)
                summary.channels[channel.id] = channel
            elif opcode == Opcode.CHUNK:
                index, per_channel, records = _chunk(Chunk.read(body), pos, length)
                for r in records:  # schemas and channels may live inside chunks
                    if isinstance(r, Schema):
                        summary.schemas[r.id] = r
                    elif isinstance(r, Channel):
                        summary.channels[r.id] = r
                if per_channel:
                    summary.chunk_indexes.append(index)
                    for cid, n in per_channel.items():
                        counts[cid] = counts.get(cid, 0) + n
                        messages += n
                kept += 1
        except Exception:  # CRCValidationError, zstd/lz4 errors, struct.error, ...
            if opcode == Opcode.CHUNK:
                lost += 1
                lost_bytes += 9 + length
        pos = end
    if truncated:
        lost_bytes += size - pos
    return summary, counts, Recovery(kept, lost, messages, size, lost_bytes, truncated)


def _chunk(chunk: Chunk, offset: int, length: int) -> tuple[ChunkIndex, dict[int, int], list[Any]]:
    """The index of one chunk (its records decompressed and CRC-checked), its message counts."""
    records = breakup_chunk(chunk, validate_crc=True)
    per_channel: dict[int, int] = {}
    for r in records:
        if type(r) is Message:
            per_channel[r.channel_id] = per_channel.get(r.channel_id, 0) + 1
    index = ChunkIndex(
        chunk_length=9 + length,
        chunk_start_offset=offset,
        compression=chunk.compression,
        compressed_size=len(chunk.data),
        message_end_time=chunk.message_end_time,
        message_index_length=0,
        message_index_offsets=dict.fromkeys(per_channel, 0),
        message_start_time=chunk.message_start_time,
        uncompressed_size=chunk.uncompressed_size,
    )
    return index, per_channel, records
