"""Temporary files and folders beside an output, named by their writer's pid, swept when it died.

``view``, ``rollout``, ``report`` and ``export`` write into a hidden name beside
their output and rename it into place at the end; a replaced folder is first set
aside under another hidden name and then removed. A writer killed in between
(SIGKILL) leaves them behind. Their names carry the writer's pid:

- ``.<name>.<pid>-<random>.tmp`` (:func:`temp_path`), the new output being written;
- ``.<name>.old-<pid>-<random>`` (:func:`old_path`), the earlier output being removed;
- ``.<name>.tmp-<pid>-<random>``, the name earlier exports used.

:func:`sweep_own_temporaries`, called by the next run of that command on the same
output before it writes, removes those of ``<name>`` whose writer is gone. Nothing
of another name or of a live pid is touched.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import uuid
from pathlib import Path

from cutpipe.core.sweep import is_alive

__all__ = ["old_path", "sweep_own_temporaries", "temp_path"]


def temp_path(out: Path) -> Path:
    """A fresh temporary name beside ``out`` for this process."""
    out = Path(out)
    return out.with_name(f".{out.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")


def old_path(out: Path) -> Path:
    """A fresh name beside ``out`` to set an earlier output aside before it is removed."""
    out = Path(out)
    return out.with_name(f".{out.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}")


def _pattern(name: str) -> re.Pattern[str]:
    n = re.escape(name)
    return re.compile(
        rf"^\.{n}\.(?:(\d+)-[0-9a-f]{{8}}\.tmp|old-(\d+)-[0-9a-f]{{8}}|tmp-(\d+)-[0-9a-f]{{8}})$"
    )


def sweep_own_temporaries(out: Path) -> list[str]:
    """Remove the temporaries beside ``out`` left by writers that are gone; their names."""
    out = Path(os.path.abspath(out))
    try:
        entries = sorted(out.parent.iterdir())
    except OSError:
        return []
    pattern, swept = _pattern(out.name), []
    for p in entries:
        m = pattern.match(p.name)
        if m is None:
            continue
        pid = int(next(g for g in m.groups() if g is not None))
        if pid == os.getpid() or is_alive(pid):
            continue
        with contextlib.suppress(OSError):
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
            swept.append(p.name)
    return swept
