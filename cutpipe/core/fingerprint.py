"""The code fingerprint of a stage: part of every cache key, so a change of algorithm is a new key.

A key that rested on hand-bumped ``*_VERSION`` constants went stale whenever
someone changed an algorithm and forgot the bump. The fingerprint of a kind
hashes the source files of every cutpipe package that computes it (the
package's ``*.py`` files and data files such as the robot's URDF, by relative
name and bytes) and the versions of the libraries whose results it stores.
Unchanged code gives the same fingerprint, so reruns keep finding their
artifacts; any edit of a stage's source gives a new key and a recomputation.

This module only reads files by name: it imports no stage (core never depends
on the stages).
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

__all__ = ["KIND_CODE", "code_fingerprint", "source_hash"]

_ROOT = Path(__file__).resolve().parent.parent  # the cutpipe package folder

#: Per artifact kind: the cutpipe packages whose code computes it, and the
#: distributions whose results it stores (their versions enter the key).
KIND_CODE: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "recording": (
        ("core", "ingest"),
        ("numpy", "opencv-python-headless", "mcap", "mcap-ros1-support", "mcap-ros2-support")
        + ("rosbags", "pyarrow"),
    ),
    "calibration": (("core", "ingest", "calibrate"), ("numpy", "scipy", "opencv-python-headless")),
    "demo": (("core", "ingest", "align"), ("numpy", "scipy", "filterpy", "dtaidistance")),
    "aligned_set": (("core", "ingest", "align"), ("numpy", "scipy", "filterpy", "dtaidistance")),
    "skill": (("core", "ingest", "learn"), ("numpy", "scipy", "scikit-learn")),
    "simulation": (("core", "ingest", "learn", "sim", "robots"), ("numpy", "scipy", "pin")),
}
_ALWAYS = ("pyarrow",)  # writes every table
_SUFFIXES = (".py", ".urdf", ".toml", ".json")


@functools.cache
def source_hash(package: Path) -> str:
    """sha256 over the source files of a package folder (relative names and bytes, sorted)."""
    h = hashlib.sha256()
    for f in sorted(p for p in package.rglob("*") if p.suffix in _SUFFIXES and p.is_file()):
        if "__pycache__" in f.parts:
            continue
        h.update(f.relative_to(package).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "absent"


@functools.cache
def code_fingerprint(kind: str) -> dict[str, str]:
    """The fingerprint of the code that computes ``kind``: package hashes and library versions.

    Returns
    -------
    dict
        ``{"cutpipe.<package>": sha256, ..., "<distribution>": version, ...}``;
        an unknown kind hashes every package of :data:`KIND_CODE`.
    """
    packages, dists = KIND_CODE.get(
        kind,
        (
            tuple(sorted({p for ps, _ in KIND_CODE.values() for p in ps})),
            tuple(sorted({d for _, ds in KIND_CODE.values() for d in ds})),
        ),
    )
    out = {f"cutpipe.{p}": source_hash(_ROOT / p) for p in packages}
    out.update({d: _version(d) for d in sorted({*dists, *_ALWAYS})})
    return out
