"""The exclusive-create lock file: several processes, stale holders, no two holders."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from pathlib import Path
from typing import Any

from cutpipe.core.locks import Holder, LockFile

CTX = mp.get_context("spawn")


def _worker(path: str, n: int, inside: Any, overlaps: Any, entries: Any, stale_s: float) -> None:
    for _ in range(n):
        with LockFile(Path(path), stale_after_s=stale_s):
            with inside.get_lock():
                inside.value += 1
                if inside.value > 1:
                    overlaps.value += 1
            time.sleep(0.002)
            with entries.get_lock():
                entries.value += 1
            with inside.get_lock():
                inside.value -= 1


def _run_many(path: Path, procs: int, n: int, stale_s: float = 30.0) -> tuple[int, int]:
    inside, overlaps, entries = CTX.Value("i", 0), CTX.Value("i", 0), CTX.Value("i", 0)
    ps = [
        CTX.Process(target=_worker, args=(str(path), n, inside, overlaps, entries, stale_s))
        for _ in range(procs)
    ]
    for p in ps:
        p.start()
    for p in ps:
        p.join(60)
        assert p.exitcode == 0
    return overlaps.value, entries.value


def test_four_processes_never_overlap_in_the_critical_section(tmp_path: Path) -> None:
    lock = tmp_path / "k.lock"
    overlaps, entries = _run_many(lock, procs=4, n=15)
    assert overlaps == 0
    assert entries == 60
    assert not lock.exists()


def _hold_forever(path: str) -> None:
    with LockFile(Path(path)):
        time.sleep(600)


def test_the_lock_of_a_killed_holder_is_broken_by_exactly_one_of_many_waiters(
    tmp_path: Path,
) -> None:
    lock = tmp_path / "k.lock"
    holder = CTX.Process(target=_hold_forever, args=(str(lock),))
    holder.start()
    while Holder.read(lock) is None:
        time.sleep(0.01)
    assert Holder.read(lock).pid == holder.pid  # type: ignore[union-attr]
    os.kill(holder.pid, signal.SIGKILL)  # type: ignore[arg-type]
    holder.join()
    # Three waiters race to break the dead holder's lock; still never two holders.
    overlaps, entries = _run_many(lock, procs=3, n=5)
    assert overlaps == 0 and entries == 15
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing set aside is left


def test_a_lock_of_another_host_is_broken_only_after_its_heartbeat_stops(tmp_path: Path) -> None:
    lock = tmp_path / "k.lock"
    lock.write_text(Holder("elsewhere", 1, time.time(), "t0").dumps())
    t0 = time.monotonic()
    with LockFile(lock, stale_after_s=0.4) as held:
        waited = time.monotonic() - t0
        assert [h.token for h in held.broken] == ["t0"]
    assert waited >= 0.4
    assert not lock.exists()


def _hold_for(path: str, seconds: float) -> None:
    with LockFile(Path(path), stale_after_s=0.3, heartbeat_s=0.05):
        time.sleep(seconds)
        Path(path).with_name("released").touch()


def test_a_live_holder_with_a_heartbeat_is_not_broken(tmp_path: Path) -> None:
    """Its pid can't be checked from "another host": the refreshed mtime keeps it held."""
    lock = tmp_path / "k.lock"
    holder = CTX.Process(target=_hold_for, args=(str(lock), 1.5))
    holder.start()
    while Holder.read(lock) is None:
        time.sleep(0.01)
    real = Holder.read(lock)
    assert real is not None
    # Pretend the holder is on another host: only the heartbeat can keep it.
    tmp = lock.with_name("k.tmp")
    tmp.write_text(Holder("elsewhere", real.pid, real.start, real.token).dumps())
    os.rename(tmp, lock)
    with LockFile(lock, stale_after_s=0.3) as mine:
        # Held only after the holder let go, 1.5 s later: far past stale_after_s.
        assert (tmp_path / "released").exists()
        assert mine.broken == []
    holder.join(10)
    assert holder.exitcode == 0
