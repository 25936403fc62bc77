"""The one rule for every ``-o``/``--out``: never replace what cutpipe did not make.

- A *store* folder (``ingest``, ``calibrate``, ``align``, ``fit``, ``simulate``,
  ``run``) is only ever added to: it may be new, empty or an existing folder,
  never a file (:func:`check_store_root`).
- A *marked folder* (``report -o``) is written new, or replaces an existing
  folder only if that folder carries the marker file cutpipe writes inside
  every such folder (:func:`check_replaceable_folder`, :func:`write_marker`).
- An *output file* (``view -o``, ``rollout --out``, ``synth``) is written new,
  or replaces an existing file only if that file is recognisably one cutpipe
  writes of that sort (:func:`check_replaceable_file`).

Anything else is refused with one line (:class:`OutputError`) before anything
is written, moved or deleted.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable
from pathlib import Path

from cutpipe.core.errors import OutputError

__all__ = [
    "REPORT_MARKER",
    "check_replaceable_file",
    "check_replaceable_folder",
    "check_store_root",
    "starts_with",
    "write_marker",
]

#: The file cutpipe writes inside every report folder: only such a folder is ever replaced.
REPORT_MARKER = ".cutpipe-report"


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return path.lstat()
    except FileNotFoundError:
        return None


def check_store_root(path: Path) -> None:
    """Refuse a store ``--out`` that exists and is not a folder (a file, a dangling link)."""
    st = _lstat(Path(path))
    if st is None:
        return
    if not Path(path).is_dir():
        raise OutputError(f"--out {path}: exists and is not a folder; name a store folder")


def check_replaceable_folder(path: Path, marker: str, what: str) -> None:
    """Refuse an output folder that exists and is not one cutpipe marked with ``marker``.

    Parameters
    ----------
    path : the output folder
    marker : the name of the marker file cutpipe writes inside such folders
    what : what the folder is, for the message ("report folder")
    """
    path = Path(os.path.abspath(path))
    st = _lstat(path)
    if st is None:
        return
    if stat.S_ISLNK(st.st_mode):
        raise OutputError(f"-o {path}: is a symbolic link; name a new {what}")
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"-o {path}: exists and is a file, not a {what}; name a new folder")
    m = _lstat(path / marker)
    if m is None or not stat.S_ISREG(m.st_mode):
        raise OutputError(
            f"-o {path}: exists and is not a {what} cutpipe wrote (no {marker} in it); "
            "name a new folder, or remove it yourself"
        )


def write_marker(folder: Path, marker: str, **info: str) -> None:
    """Write the marker file that makes ``folder`` replaceable by a later run."""
    from cutpipe import __version__  # importlib.metadata: only when a marker is written

    doc = {"written_by": "cutpipe", "cutpipe_version": __version__, **info}
    (Path(folder) / marker).write_text(json.dumps(doc, sort_keys=True) + "\n")


def check_replaceable_file(path: Path, is_ours: Callable[[Path], bool], what: str) -> None:
    """Refuse an output file that exists and is not a ``what`` cutpipe writes.

    Parameters
    ----------
    path : the output file
    is_ours : tells a file cutpipe wrote of this sort (by its content) from any other
    what : what the file is, for the message ("rerun recording (.rrd)")
    """
    path = Path(os.path.abspath(path))
    st = _lstat(path)
    if st is None:
        return
    if stat.S_ISDIR(st.st_mode):
        raise OutputError(f"--out {path}: is a folder; name a {what} file")
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"--out {path}: exists and is not a regular file; name a new file")
    try:
        ours = is_ours(path)
    except (OSError, ValueError):
        ours = False
    if not ours:
        raise OutputError(
            f"--out {path}: exists and is not a {what} cutpipe wrote; "
            "name a new file, or remove it yourself"
        )


def starts_with(magic: bytes) -> Callable[[Path], bool]:
    """A predicate: the file's first bytes are ``magic``."""

    def check(path: Path) -> bool:
        with path.open("rb") as fh:
            return fh.read(len(magic)) == magic

    return check
