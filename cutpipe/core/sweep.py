"""Temporary folders of writers that died: recognised by their owner record, swept on open.

Every write of the store goes to ``<store>/.tmp-<kind>-<pid>-<random>/`` and is
renamed into place at the end. A writer killed in between (SIGKILL, power
loss) leaves its temporary folder behind. Each one holds an owner record,
``.owner``: host name, pid and the process's start time. When a store is
opened, a temporary folder is removed if

- its owner ran on this host and is gone (no such pid, or the pid now belongs
  to a process started at another time), or
- its owner ran on another host and it is older than :data:`STALE_S`.

A folder without a readable record is judged by the pid in its name.

Nothing else is ever removed: only folders named ``.tmp-*`` by the store.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import time
from pathlib import Path

__all__ = ["OWNER", "STALE_S", "is_alive", "sweep_dead_writes", "write_owner"]

OWNER = ".owner"
#: A temporary folder without a live owner on this host is swept after this long, s.
STALE_S = 24 * 3600.0
_TMP = re.compile(r"^\.tmp-[a-z_]+-(\d+)-[0-9a-f]{8}$")


def _start_time(pid: int) -> str | None:
    """The start time of process ``pid`` (Linux ``/proc``), None where unknown."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def is_alive(pid: int) -> bool:
    """True if a process of this pid exists (it may belong to another user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_owner(folder: Path) -> None:
    """Record this process as the owner of a temporary folder."""
    pid = os.getpid()
    doc = {"host": socket.gethostname(), "pid": pid, "start": _start_time(pid)}
    (folder / OWNER).write_text(json.dumps(doc))


def _dead(folder: Path, pid_in_name: int, now: float) -> bool:
    try:
        doc = json.loads((folder / OWNER).read_text())
        host, pid, start = str(doc["host"]), int(doc["pid"]), doc.get("start")
    except (OSError, ValueError, KeyError, TypeError):
        # No record (killed while it was being written or removed): the pid in the name.
        host, pid, start = socket.gethostname(), pid_in_name, None
    if host == socket.gethostname():
        if not is_alive(pid):
            return True
        if start is not None and _start_time(pid) not in (None, start):
            return True  # the pid was reused by a later process
        return False
    try:
        age = now - folder.stat().st_mtime
    except OSError:
        return False
    return age > STALE_S


def sweep_dead_writes(root: Path) -> list[str]:
    """Remove the temporary folders of dead writers in a store; their names.

    Parameters
    ----------
    root : the store folder (need not exist)
    """
    if not root.is_dir():
        return []
    swept = []
    now = time.time()
    for p in sorted(root.iterdir()):
        m = _TMP.match(p.name)
        if m is None or p.is_symlink() or not p.is_dir():
            continue
        if int(m.group(1)) == os.getpid() or not _dead(p, int(m.group(1)), now):
            continue
        with contextlib.suppress(OSError):
            shutil.rmtree(p)
            swept.append(p.name)
    return swept
