"""Verify, don't trust: the checks of an artifact folder's data files against its manifest.

Used by :func:`cutpipe.core.artifacts.open_artifact` (docs/data-safety.md):
names in ``files`` must be plain names inside the folder, data files must be
regular files (``lstat``: no links), and every data file's sha256 is
recomputed and compared, whatever the manifest lists.
"""

from __future__ import annotations

import hashlib
import os
import stat
from pathlib import Path
from typing import Any

from cutpipe.core.errors import ArtifactError

__all__ = ["DATA_SUFFIXES", "data_file_hashes", "data_files", "hash_path", "verified_files"]

#: The suffixes of an artifact's data files: what the content hash covers.
DATA_SUFFIXES = (".parquet", ".npz")
_BLOCK = 1 << 20


def hash_path(path: Path) -> str:
    """sha256 of a file's bytes, or of a folder's files (relative names and bytes, sorted)."""
    h = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for f in files:
        if f is not path:
            h.update(f.relative_to(path).as_posix().encode() + b"\0")
        with f.open("rb") as fh:
            while block := fh.read(_BLOCK):
                h.update(block)
    return h.hexdigest()


def _is_plain_name(name: object) -> bool:
    """A file name inside the folder itself: no separator, no ``..``, not absolute."""
    return (
        isinstance(name, str)
        and name not in ("", ".", "..")
        and "/" not in name
        and "\\" not in name
        and "\0" not in name
        and not os.path.isabs(name)
    )


def data_files(folder: Path) -> list[Path]:
    """The data files of an artifact folder (``*.parquet``, ``*.npz``), sorted; no symlinks.

    Checked with ``lstat``: a data file that is a symbolic link (or not a regular
    file) is refused, so an artifact never reads outside its folder.
    """
    out = []
    for p in sorted(folder.iterdir()):
        if p.suffix not in DATA_SUFFIXES:
            continue
        mode = p.lstat().st_mode
        if stat.S_ISLNK(mode) or not stat.S_ISREG(mode):
            raise ArtifactError(
                f"{folder}: data file {p.name} is a link or not a regular file; "
                "an artifact holds its own files"
            )
        out.append(p)
    return out


def data_file_hashes(folder: Path) -> dict[str, str]:
    """sha256 of every data file of an artifact folder (``*.parquet``, ``*.npz``), by name."""
    return {p.name: hash_path(p) for p in data_files(folder)}


def verified_files(path: Path, manifest: dict[str, Any], manifest_name: str) -> dict[str, str]:
    """The data files' hashes, recomputed; the manifest's ``files`` (if any) must equal them.

    Every data file in the folder is hashed, whatever the manifest lists: a file
    left out of ``files`` is still verified, and a listed name must be a plain
    file name inside the folder. The messages name only files of the folder.
    """
    listed = manifest.get("files")
    if listed is not None:
        if not isinstance(listed, dict) or not all(isinstance(v, str) for v in listed.values()):
            raise ArtifactError(
                f"{path / manifest_name}: 'files' must map file names to sha256 hex"
            )
        bad = sum(not _is_plain_name(name) for name in listed)
        if bad:
            what = "entry is" if bad == 1 else "entries are"
            raise ArtifactError(
                f"{path / manifest_name}: {bad} 'files' {what} not "
                "a plain file name inside the artifact folder; refused"
            )
    actual = data_file_hashes(path)
    if listed is None:
        return actual
    for name in sorted(listed):
        f = path / name
        try:
            mode = f.lstat().st_mode
        except FileNotFoundError:
            raise ArtifactError(
                f"{path}: data file {name} listed in the manifest is missing"
            ) from None
        if stat.S_ISLNK(mode) or not stat.S_ISREG(mode):
            raise ArtifactError(f"{path}: data file {name} is a link or not a regular file")
        digest = actual.get(name) or hash_path(f)
        if digest != listed[name]:
            raise ArtifactError(f"{f}: content does not match its manifest hash (modified?)")
    unlisted = sorted(set(actual) - set(listed))
    if unlisted:
        raise ArtifactError(
            f"{path}: data file {unlisted[0]} is not listed in the manifest (added or renamed?)"
        )
    return {name: listed[name] for name in sorted(listed)}
