"""A truncated MCAP (no footer, no summary) gives its complete chunks, and says what was lost."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader

from cutpipe.core.errors import IngestError
from cutpipe.ingest.containers import open_recording
from tests.ingest.foreign_writers import wrench, write_foreign

T0 = 1_700_000_000_000_000_000
WRENCH = "/ft_sensor/wrench"


def clean(tmp_path: Path, fmt: str) -> Path:
    msgs = [wrench(T0 + i * 1_000_000, force=(i, -i, 0.5 * i)) for i in range(600)]
    return write_foreign(tmp_path / "demo.mcap", fmt, msgs, chunk_size=3000)


def chunks(path: Path) -> list[tuple[int, int]]:
    """(start, end) offsets of every chunk, from the intact file's summary."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    idx = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    return [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length) for c in idx]


def rows(path: Path) -> list[tuple[int, bytes]]:
    with open_recording(path) as rec:
        return [(t, bytes(raw)) for _, t, raw in rec.raw_messages([WRENCH])]


@pytest.mark.parametrize("fmt", ["mcap-ros2", "mcap-ros1"])
def test_a_truncated_mcap_ingests_its_complete_chunks(tmp_path: Path, fmt: str) -> None:
    path = clean(tmp_path, fmt)
    full = rows(path)
    ends = [end for _, end in chunks(path)]
    assert len(ends) > 5
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: ends[3] + 100])  # four chunks complete, the fifth cut in its middle
    with open_recording(cut) as rec:
        got = [(t, bytes(raw)) for _, t, raw in rec.raw_messages([WRENCH])]
        assert rec.recovery is not None and rec.recovery["chunks_kept"] == 4
        assert rec.recovery["truncated"] and rec.recovery["bytes_lost"] > 0
        assert rec.topics[WRENCH].count == len(got)
        assert any("recovered 4 complete chunks" in w for w in rec.warnings)
    assert 0 < len(got) < len(full) and got == full[: len(got)]  # exactly the intact prefix


def test_a_damaged_chunk_of_a_truncated_mcap_is_skipped_and_counted(tmp_path: Path) -> None:
    path = clean(tmp_path, "mcap-ros2")
    ends = [end for _, end in chunks(path)]
    data = bytearray(path.read_bytes()[: ends[4]])
    third = chunks(path)[2][0]
    data[third + 100 : third + 110] = bytes(10)  # inside the third chunk's records
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(bytes(data))
    with open_recording(cut) as rec:
        got = rows(cut)
        assert rec.recovery is not None
        assert rec.recovery["chunks_lost"] == 1 and rec.recovery["chunks_kept"] == 4
    full = rows(path)
    assert set(got) < set(full)


def test_a_truncated_mcap_without_a_complete_chunk_is_refused(tmp_path: Path) -> None:
    path = clean(tmp_path, "mcap-ros2")
    ends = [end for _, end in chunks(path)]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: ends[0] - 10])
    with pytest.raises(IngestError, match="cut.mcap: truncated or corrupt MCAP with no complete"):
        open_recording(cut)
