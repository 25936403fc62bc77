"""The one gate of every ``-o``/``--out``: never replace what cutpipe did not make.

Every command that writes calls these before any work starts:

- No output may be, or lie inside, an artifact folder (a folder holding a cutpipe
  ``manifest.json``) or the store's bookkeeping (``.locks``, ``.tmp-*``,
  ``.damaged-*``), however it is spelled (``.``, ``..``, a link on the way):
  :func:`check_not_inside_artifact`.
- No output may be a symbolic link, dangling or not: it is never followed.
- A *store* folder (``ingest``, ``calibrate``, ``align``, ``fit``, ``simulate``,
  ``run``) is only ever added to: it may be new or an existing folder, never a
  file (:func:`check_store_root`).
- A *marked folder* (``report -o``) is written new, or replaces an existing folder
  only if that folder holds the marker file cutpipe writes inside every such folder
  (:func:`check_replaceable_folder`, :func:`write_marker`).
- An *output file* (``view -o``, ``rollout --out``, ``run --stamp``) is written new,
  or replaces an existing file only if the ledger beside it, :data:`LEDGER`, says
  cutpipe wrote that file of that sort with exactly those bytes
  (:func:`check_replaceable_file`, :func:`record_output`). Nothing is guessed from
  a file's first bytes or its JSON type.

Anything else is refused with one line (:class:`OutputError`) before anything is
written, moved or deleted.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path

from cutpipe.core.errors import OutputError

__all__ = [
    "LEDGER",
    "REPORT_MARKER",
    "check_not_inside_artifact",
    "check_output_folder",
    "check_replaceable_file",
    "check_replaceable_folder",
    "check_store_root",
    "is_recorded",
    "record_output",
    "write_marker",
]

#: The file cutpipe writes inside every report folder: only such a folder is ever replaced.
REPORT_MARKER = ".cutpipe-report"
#: The ledger of the output files cutpipe wrote in a folder: name -> {what, sha256}.
LEDGER = ".cutpipe-written"
#: The store's own entries (locks, temporary and set-aside folders).
_BOOKKEEPING = re.compile(r"^\.(locks|tmp-.+|damaged-.+)$")
_MANIFEST = "manifest.json"
_MAX_MANIFEST = 64 << 20


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return path.lstat()
    except (FileNotFoundError, NotADirectoryError):
        return None


def _is_artifact_folder(folder: Path) -> bool:
    """``folder`` holds a cutpipe manifest (a JSON object with a kind and a schema version).

    Another tool's ``manifest.json`` (one without both) does not make a folder an artifact.
    """
    m = folder / _MANIFEST
    try:
        if not m.is_file() or m.stat().st_size > _MAX_MANIFEST:
            return m.is_file()
        doc = json.loads(m.read_bytes())
    except (OSError, ValueError, RecursionError):
        return True  # unreadable: treat it as an artifact's, never write into it
    return isinstance(doc, dict) and isinstance(doc.get("kind"), str) and "schema_version" in doc


def check_not_inside_artifact(path: Path, option: str = "--out") -> None:
    """Refuse an output that is, or lies inside, an artifact folder or the store's bookkeeping.

    Both the path as given (made absolute) and its real location (links resolved)
    are checked, from the path itself up to the root.
    """
    given = Path(os.path.abspath(path))
    real = Path(os.path.realpath(given))
    for start in dict.fromkeys([given, real]):
        for folder in [start, *start.parents]:
            if _BOOKKEEPING.match(folder.name):
                raise OutputError(
                    f"{option} {path}: lies inside the store's own {folder.name}; "
                    "name a path outside it"
                )
            if _is_artifact_folder(folder):
                raise OutputError(
                    f"{option} {path}: lies inside the artifact {folder}; an artifact holds "
                    "only its own files: name a path outside it"
                )


def _refuse_link(path: Path, st: os.stat_result | None, option: str) -> None:
    if st is not None and stat.S_ISLNK(st.st_mode):
        raise OutputError(f"{option} {path}: is a symbolic link (never followed); name a new path")


def check_store_root(path: Path, option: str = "--out") -> None:
    """Refuse a store folder that is a link, a file, or inside an artifact or bookkeeping."""
    st = _lstat(Path(path))
    _refuse_link(Path(path), st, option)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{option} {path}: exists and is not a folder; name a store folder")
    check_not_inside_artifact(path, option)


def check_output_folder(path: Path, what: str, option: str = "-o") -> bool:
    """Refuse an output folder that is a link, lies in an artifact, or exists as a file.

    Returns
    -------
    exists : True if the folder exists (the caller decides whether it may be replaced)
    """
    path = Path(os.path.abspath(path))
    st = _lstat(path)
    _refuse_link(path, st, option)
    check_not_inside_artifact(path, option)
    if st is None:
        return False
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{option} {path}: exists and is a file, not a {what}; name a new folder")
    return True


def check_replaceable_folder(path: Path, marker: str, what: str, option: str = "-o") -> None:
    """Refuse an output folder that exists and is not one cutpipe marked with ``marker``.

    Parameters
    ----------
    path : the output folder
    marker : the name of the marker file cutpipe writes inside such folders
    what : what the folder is, for the message ("report folder")
    option : the option named in the message
    """
    path = Path(os.path.abspath(path))
    if not check_output_folder(path, what, option):
        return
    m = _lstat(path / marker)
    if m is None or not stat.S_ISREG(m.st_mode):
        raise OutputError(
            f"{option} {path}: exists and is not a {what} cutpipe wrote (no {marker} in it); "
            "name a new folder, or remove it yourself"
        )


def write_marker(folder: Path, marker: str, **info: str) -> None:
    """Write the marker file that makes ``folder`` replaceable by a later run."""
    from cutpipe import __version__  # importlib.metadata: only when a marker is written

    doc = {"written_by": "cutpipe", "cutpipe_version": __version__, **info}
    (Path(folder) / marker).write_text(json.dumps(doc, sort_keys=True) + "\n")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        while block := fh.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def _ledger(folder: Path) -> dict[str, dict[str, str]]:
    try:
        doc = json.loads((folder / LEDGER).read_text())
    except (OSError, ValueError, RecursionError):
        return {}
    if not isinstance(doc, dict) or not isinstance(doc.get("files"), dict):
        return {}
    return {k: v for k, v in doc["files"].items() if isinstance(v, dict)}


def is_recorded(path: Path, what: str) -> bool:
    """The ledger beside ``path`` lists it as a ``what`` cutpipe wrote, with these bytes."""
    path = Path(os.path.abspath(path))
    entry = _ledger(path.parent).get(path.name)
    if entry is None or entry.get("what") != what:
        return False
    try:
        return entry.get("sha256") == _sha256(path)
    except OSError:
        return False


def record_output(path: Path, what: str) -> None:
    """Note in the ledger beside ``path`` that cutpipe wrote it (a ``what``), with its sha256.

    The ledger is rewritten atomically; a lost entry (two writers at once) only
    makes a later run refuse to replace that file, never replace a user's.
    """
    path = Path(os.path.abspath(path))
    files = _ledger(path.parent)
    files = {k: v for k, v in files.items() if (path.parent / k).is_file()}
    files[path.name] = {"what": what, "sha256": _sha256(path)}
    doc = {"written_by": "cutpipe", "kind": "output-ledger", "files": files}
    from cutpipe.core.tmpfiles import sweep_own_temporaries, temp_path

    sweep_own_temporaries(path.parent / LEDGER)
    tmp = temp_path(path.parent / LEDGER)
    try:
        tmp.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, path.parent / LEDGER)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def check_replaceable_file(
    path: Path,
    what: str,
    option: str = "--out",
    is_ours: Callable[[Path], bool] | None = None,
) -> None:
    """Refuse an output file that exists and is not a ``what`` cutpipe wrote.

    Parameters
    ----------
    path : the output file
    what : what the file is, for the ledger and the message ("rerun recording (.rrd)")
    option : the option named in the message
    is_ours : tells a file cutpipe wrote from any other; default: :func:`is_recorded`
    """
    path = Path(os.path.abspath(path))
    st = _lstat(path)
    _refuse_link(path, st, option)
    check_not_inside_artifact(path.parent, option)
    if _BOOKKEEPING.match(path.name) or path.name in (LEDGER, REPORT_MARKER, _MANIFEST):
        raise OutputError(f"{option} {path}: is a name cutpipe keeps for itself; name another")
    if st is None:
        return
    if stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{option} {path}: is a folder; name a {what} file")
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{option} {path}: exists and is not a regular file; name a new file")
    try:
        ours = (is_ours or (lambda p: is_recorded(p, what)))(path)
    except (OSError, ValueError):
        ours = False
    if not ours:
        raise OutputError(
            f"{option} {path}: exists and is not a {what} cutpipe wrote; "
            "name a new file, or remove it yourself"
        )
