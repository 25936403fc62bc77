"""An exclusive lock file that holds on shared storage (NFS, Lustre, mounted buckets).

``flock`` is not reliable on network filesystems, so the store's per-key lock
does not use it. A holder creates the lock file with ``O_CREAT | O_EXCL``
(atomic on every POSIX filesystem, NFSv3 and later included) and writes who it
is into it: host, pid, start time and a random token. While it holds the lock
a heartbeat thread refreshes the file's mtime.

A waiter breaks a lock only when it is *stale*:

* its holder runs on this host and its pid is dead (broken at once), or
* its mtime has not changed for ``stale_after_s`` seconds of the waiter's own
  clock (the holder died on another host; no clock is compared across hosts).

Breaking is done under a second exclusive-create file (``<lock>.break``) and
re-checked there: the breaker renames the lock aside only if it still holds
the token that was judged stale, so two waiters never both break, and a fresh
lock created in between is never taken away ("no two holders"). A breaker
that dies while breaking (a few milliseconds) leaves a ``.break`` file that is
itself set aside after ``stale_after_s``, by rename-then-check.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import threading
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_STALE_AFTER_S", "Holder", "LockFile", "pid_alive"]

#: A lock whose mtime stood still this long (waiter's clock) is stale. It must exceed
#: the filesystem's attribute cache time (NFS ``actimeo``, 60 s at most by default).
DEFAULT_STALE_AFTER_S = float(os.environ.get("CUTPIPE_LOCK_STALE_S", "120"))
_POLL_S = (0.01, 0.25)


@dataclass(frozen=True)
class Holder:
    """Who holds a lock file (its JSON content)."""

    host: str
    pid: int
    start: float
    token: str

    @classmethod
    def me(cls) -> Holder:
        return cls(socket.gethostname(), os.getpid(), time.time(), uuid.uuid4().hex)

    @classmethod
    def read(cls, path: Path) -> Holder | None:
        """The holder written in ``path``; None if it is gone or not (yet) complete."""
        try:
            doc: Any = json.loads(path.read_text())
            return cls(str(doc["host"]), int(doc["pid"]), float(doc["start"]), str(doc["token"]))
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def dumps(self) -> str:
        return json.dumps(vars(self), sort_keys=True)


def pid_alive(pid: int) -> bool:
    """Whether a process of this pid exists on this host."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime
    except OSError:
        return None


def _create(path: Path, holder: Holder) -> bool:
    """Create ``path`` exclusively with the holder's record; False if it exists."""
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    try:
        os.write(fd, holder.dumps().encode())
        os.fsync(fd)
    finally:
        os.close(fd)
    return True


class _Watch:
    """A waiter's view of one lock file: when its mtime last changed, by the waiter's clock."""

    def __init__(self) -> None:
        self.mtime: float | None = None
        self.since = time.monotonic()

    def still_for(self, path: Path) -> float:
        m = _mtime(path)
        if m != self.mtime:
            self.mtime, self.since = m, time.monotonic()
        return time.monotonic() - self.since


class LockFile:
    """An exclusive lock on ``path`` for processes on any host that share the folder.

    Parameters
    ----------
    path : the lock file (its folder must exist)
    stale_after_s : seconds without a heartbeat after which a lock is broken
    heartbeat_s : seconds between mtime refreshes while held (default stale_after_s / 4)

    ``with LockFile(p) as lock:`` blocks until held; ``lock.broken`` lists the
    stale holders this acquisition set aside (a caller may clean up after them).
    """

    def __init__(
        self, path: Path, stale_after_s: float | None = None, heartbeat_s: float | None = None
    ) -> None:
        self.path = Path(path)
        self.stale_after_s = DEFAULT_STALE_AFTER_S if stale_after_s is None else stale_after_s
        self.heartbeat_s = heartbeat_s if heartbeat_s is not None else self.stale_after_s / 4
        self.broken: list[Holder] = []
        self._me: Holder | None = None
        self._stop = threading.Event()
        self._beat: threading.Thread | None = None
        self._guard_watch = _Watch()

    def __enter__(self) -> LockFile:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def acquire(self) -> None:
        """Block until this process holds the lock."""
        me = Holder.me()
        watch = _Watch()
        delay = _POLL_S[0]
        while not _create(self.path, me):
            holder = Holder.read(self.path)
            still = watch.still_for(self.path)
            if self._is_stale(holder, still):
                self._break(holder)
                continue
            time.sleep(delay)
            delay = min(delay * 1.5, _POLL_S[1])
        self._me = me
        self._stop.clear()
        self._beat = threading.Thread(target=self._heartbeat, name="cutpipe-lock", daemon=True)
        self._beat.start()

    def release(self) -> None:
        """Stop the heartbeat and remove the lock if it is still this holder's."""
        self._stop.set()
        if self._beat is not None:
            self._beat.join()
            self._beat = None
        me, self._me = self._me, None
        if me is not None and self.held_by(me):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path)

    def held_by(self, holder: Holder) -> bool:
        current = Holder.read(self.path)
        return current is not None and current.token == holder.token

    def _heartbeat(self) -> None:
        while not self._stop.wait(self.heartbeat_s):
            me = self._me
            if me is not None and self.held_by(me):
                with contextlib.suppress(OSError):
                    os.utime(self.path)

    def _is_stale(self, holder: Holder | None, still_s: float) -> bool:
        if holder is not None and holder.host == socket.gethostname():
            if not pid_alive(holder.pid):
                return True
        # Unreadable (being written, or its writer died mid-write) or on another host:
        # stale only once its mtime has stood still long enough.
        return still_s > self.stale_after_s

    def _break(self, seen: Holder | None) -> None:
        """Set the lock aside if it is still the one judged stale (under ``.break``)."""
        guard = self.path.with_name(self.path.name + ".break")
        me = Holder.me()
        if not _create(guard, me):
            held = Holder.read(guard)
            if held is not None and held.host == me.host and not pid_alive(held.pid):
                _rename_if(guard, held)
            elif self._guard_watch.still_for(guard) > self.stale_after_s:
                _rename_if(guard, held)
            time.sleep(_POLL_S[0])
            return
        try:
            current = Holder.read(self.path)
            same = (current is None and seen is None) or (
                current is not None and seen is not None and current.token == seen.token
            )
            if same and _rename_if(self.path, current):
                if current is not None:
                    self.broken.append(current)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(guard)


def _rename_if(path: Path, expected: Holder | None) -> bool:
    """Rename ``path`` aside, then check it held ``expected``; put it back if not."""
    aside = path.with_name(f"{path.name}.stale-{uuid.uuid4().hex[:8]}")
    try:
        os.rename(path, aside)
    except FileNotFoundError:
        return False
    found = Holder.read(aside)
    ok = (found is None and expected is None) or (
        found is not None and expected is not None and found.token == expected.token
    )
    if not ok:
        # Not the file judged stale: give it back (link fails only if the name was retaken).
        with contextlib.suppress(OSError):
            os.link(aside, path)
    with contextlib.suppress(OSError):
        os.unlink(aside)
    return ok


@contextlib.contextmanager
def locked(path: Path, stale_after_s: float | None = None) -> Iterator[LockFile]:
    """``with locked(path) as lock:`` — a :class:`LockFile` held for the block."""
    lock = LockFile(path, stale_after_s)
    with lock:
        yield lock
