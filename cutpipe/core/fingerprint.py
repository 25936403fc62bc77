"""The code fingerprint of a stage: part of every cache key, so a change of algorithm is a new key.

The fingerprint of a kind hashes the source of every cutpipe module that the
kind's stage can run: the *import closure* of the stage's entry modules
(:data:`KIND_ENTRY`), found by reading the sources, never by importing them.
Every ``import`` and ``from … import`` counts, at module level or inside a
function (the stages import their heavy libraries lazily), relative or absolute,
and so does every string constant that names a cutpipe module (the registries'
``"cutpipe.sim.pps:run_pps"``, the packages' lazy-attribute maps). A module that
calls ``importlib.import_module`` on a computed name depends on every module of
its package (this module's own names of the entry modules aside). Data files
(``.urdf``, ``.toml``, ``.json``) in the folder of a module of the closure are
hashed with it. The versions of the distributions
whose modules the closure imports enter the fingerprint too (pyarrow always:
it writes every table).

The closure over-approximates what a run executes (an ``if TYPE_CHECKING``
import counts): an edit can change a key that did not need changing, never the
reverse. Unchanged code gives the same fingerprint, so reruns find their
artifacts; an edit of any module a stage reaches gives a new key.

This module reads files by name: it imports no stage (core never depends on
the stages).
"""

from __future__ import annotations

import functools
import hashlib
import re
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["DISTRIBUTION_OF", "KIND_ENTRY", "code_fingerprint", "code_modules", "source_hash"]

_ROOT = Path(__file__).resolve().parent.parent  # the cutpipe package folder

#: Per artifact kind: the modules through which cutpipe computes it (the runner of its
#: stage, and the cluster's share of the work where a Dask run computes part of it).
KIND_ENTRY: dict[str, tuple[str, ...]] = {
    "recording": ("cutpipe.ingest.run", "cutpipe.cluster.detect"),
    "calibration": ("cutpipe.calibrate.run",),
    "demo": ("cutpipe.align.run",),
    "aligned_set": ("cutpipe.align.run",),
    "skill": ("cutpipe.learn.run",),
    "simulation": ("cutpipe.sim.run",),
}
_ALWAYS = ("pyarrow",)  # writes every table
_DATA_SUFFIXES = (".urdf", ".toml", ".json")


def _module_file(name: str, root: Path) -> Path | None:
    """The source file of cutpipe module ``name`` under ``root`` (the cutpipe folder)."""
    parts = name.split(".")
    if parts[0] != "cutpipe":
        return None
    base = root.joinpath(*parts[1:])
    for f in (base / "__init__.py", base.with_suffix(".py")):
        if f.is_file():
            return f
    return None


def _resolve(name: str, root: Path) -> str | None:
    """The longest prefix of dotted ``name`` that is a cutpipe module, or None."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        cand = ".".join(parts[:n])
        if _module_file(cand, root) is not None:
            return cand
    return None


def _package_modules(pkg: str, root: Path) -> set[str]:
    folder = _module_file(pkg, root)
    if folder is None or folder.name != "__init__.py":
        return set()
    out = set()
    for f in folder.parent.rglob("*.py"):
        if "__pycache__" in f.parts:
            continue
        rel = f.relative_to(root).with_suffix("")
        parts = ("cutpipe", *rel.parts)
        out.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


_IMPORT = re.compile(
    r"^[ \t]*(?:from[ \t]+(?P<src>\.*[\w.]*)[ \t]+import[ \t]+(?P<names>\([^)]*\)|[^\n#]+)"
    r"|import[ \t]+(?P<mods>[\w., \t]+))",
    re.MULTILINE,
)
_NAMED = re.compile(r"""["'](cutpipe(?:\.\w+)+)(?::\w+)?["']""")
_DYNAMIC = re.compile(r"import_module\((?![\"'])")


@functools.cache
def _edges(name: str, root: Path) -> tuple[frozenset[str], frozenset[str]]:
    """(cutpipe modules, top-level third-party names) that module ``name`` imports.

    Read with regular expressions, not parsed: a docstring's example import counts too
    (an over-approximation, as the closure is meant to be).
    """
    file = _module_file(name, root)
    assert file is not None
    text = file.read_text(encoding="utf-8")
    package = name if file.name == "__init__.py" else name.rpartition(".")[0]
    mods: set[str] = set()
    others: set[str] = set()

    def add(target: str) -> None:
        if target.split(".")[0] != "cutpipe":
            if target:
                others.add(target.split(".")[0])
            return
        found = _resolve(target, root)
        if found is not None:
            mods.add(found)

    for m in _IMPORT.finditer(text):
        if m.group("mods"):
            for part in m.group("mods").split(","):
                add(part.split()[0] if part.split() else "")
            continue
        src = m.group("src")
        level = len(src) - len(src.lstrip("."))
        if level:
            base = package.split(".")
            base = base[: len(base) - (level - 1)]
            target = ".".join(base + ([src.lstrip(".")] if src.lstrip(".") else []))
        else:
            target = src
        add(target)
        if target.startswith("cutpipe"):  # `from pkg import submodule`
            for alias in m.group("names").strip("()").split(","):
                if alias.split():
                    add(f"{target}.{alias.split()[0]}")
    if name != __name__:  # this module names the entry modules as strings
        for m in _NAMED.finditer(text):
            add(m.group(1))
    if _DYNAMIC.search(text):
        mods |= _package_modules(package, root)
    # importing a.b.c imports a and a.b first
    for mod in list(mods):
        parts = mod.split(".")
        mods.update(".".join(parts[:n]) for n in range(1, len(parts)))
    mods.discard(name)
    return frozenset(mods), frozenset(others)


def _closure(entries: tuple[str, ...], root: Path) -> tuple[list[str], set[str]]:
    seen: set[str] = set()
    others: set[str] = set()
    todo = [e for e in entries if _module_file(e, root) is not None]
    for e in list(todo):
        parts = e.split(".")
        todo.extend(".".join(parts[:n]) for n in range(1, len(parts)))
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        mods, ext = _edges(m, root)
        others |= ext
        todo.extend(mods - seen)
    return sorted(seen), others


def _entries(kind: str) -> tuple[str, ...]:
    """The entry modules of ``kind``; an unknown kind: every kind's."""
    return KIND_ENTRY.get(kind, tuple(sorted({*sum(KIND_ENTRY.values(), ())})))


def code_modules(kind: str, root: Path = _ROOT) -> list[str]:
    """The cutpipe modules whose source enters ``kind``'s fingerprint (sorted names)."""
    return _closure(_entries(kind), root)[0]


@functools.cache
def source_hash(package: Path) -> str:
    """sha256 over the source files of a package folder (relative names and bytes, sorted)."""
    h = hashlib.sha256()
    suffixes = (".py", *_DATA_SUFFIXES)
    for f in sorted(p for p in package.rglob("*") if p.suffix in suffixes and p.is_file()):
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


#: The distribution of each third-party top-level module cutpipe imports, where the names
#: differ (a test checks the map against the installed packages and the stages' imports).
DISTRIBUTION_OF: dict[str, str] = {
    "cv2": "opencv-python-headless",
    "sklearn": "scikit-learn",
    "pinocchio": "pin",
    "mcap_ros1": "mcap-ros1-support",
    "mcap_ros2": "mcap-ros2-support",
    "dask": "dask",
    "distributed": "distributed",
    "yaml": "PyYAML",
    "av": "av",
    "rerun": "rerun-sdk",
    "PIL": "pillow",
}


def _distributions(names: frozenset[str]) -> tuple[str, ...]:
    """The distributions that provide the top-level import ``names`` (stdlib aside)."""
    dists = {DISTRIBUTION_OF.get(n, n) for n in names if n not in sys.stdlib_module_names}
    return tuple(sorted({*dists, *_ALWAYS}))


def _files(modules: list[str], root: Path) -> list[Path]:
    files: set[Path] = set()
    for m in modules:
        f = _module_file(m, root)
        assert f is not None
        files.add(f)
        files.update(p for p in f.parent.iterdir() if p.suffix in _DATA_SUFFIXES and p.is_file())
    return sorted(files)


@functools.cache
def _fingerprint(kind: str, root: Path) -> tuple[tuple[str, str], ...]:
    entries = _entries(kind)
    modules, others = _closure(entries, root)
    h = hashlib.sha256()
    for f in _files(modules, root):
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    out = {"cutpipe.code": h.hexdigest(), "cutpipe.modules": str(len(modules))}
    versions = {d: _version(d) for d in _distributions(frozenset(others))}
    # a name read off a docstring that is no installed distribution is no dependency
    out.update({d: v for d, v in versions.items() if v != "absent" or d in _ALWAYS})
    return tuple(out.items())


def code_fingerprint(kind: str, root: Path = _ROOT) -> dict[str, str]:
    """The fingerprint of the code that computes ``kind``.

    Returns
    -------
    dict
        ``{"cutpipe.code": sha256 of the closure's files, "cutpipe.modules": their count,
        "<distribution>": version, ...}``; an unknown kind takes every stage's closure.
    """
    return dict(_fingerprint(kind, Path(root)))
