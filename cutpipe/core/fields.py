"""One typed accessor for manifest fields: a missing or mistyped entry is one line, no KeyError.

A manifest's ``report``, ``params`` and ``inputs`` are covered by the content
hash of a manifest cutpipe wrote (an edit is refused on opening), but not its
``tables``, nor anything of another program's or an older cutpipe's manifest
(no ``content_hash_covers``), which may hold any JSON. Every command reads such
fields through :func:`field`:

    gaps = field(art.manifest, "report.wrench.gaps", int, art.path)
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from cutpipe.core.errors import ArtifactError

__all__ = ["entries", "field", "input_path", "inputs", "optional_field"]

T = TypeVar("T")
_NAMES = {dict: "an object", list: "a list", str: "a string", int: "an integer", float: "a number"}


def _fits(value: Any, typ: type) -> bool:
    if typ is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if typ is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, typ)


def field(doc: Mapping[str, Any], dotted: str, typ: type[T], where: Path | str) -> T:
    """``doc[a][b]...`` for ``dotted`` = ``"a.b..."``, of JSON type ``typ``; else ArtifactError.

    ``bool`` is not an ``int``; an ``int`` is a ``float``.
    """
    value: Any = doc
    for i, key in enumerate(dotted.split(".")):
        if not isinstance(value, Mapping) or key not in value:
            have = ".".join(dotted.split(".")[:i]) or "the manifest"
            raise ArtifactError(
                f"{where}/manifest.json: {have} has no {key!r} (edited?); recompute the artifact"
            )
        value = value[key]
    if not _fits(value, typ):
        raise ArtifactError(
            f"{where}/manifest.json: {dotted} must be {_NAMES.get(typ, typ.__name__)}, "
            f"got {type(value).__name__} (edited?); recompute the artifact"
        )
    return float(value) if typ is float else value  # type: ignore[return-value]


def entries(doc: Mapping[str, Any], dotted: str, where: Path | str) -> dict[str, Any]:
    """The object at ``dotted`` (absent anywhere on the way: empty), each entry an object.

    Raises ArtifactError when something on the way is there but not an object.
    """
    value: Any = doc
    for key in dotted.split("."):
        if not isinstance(value, Mapping) or key not in value:
            return {}
        value = value[key]
    out = field(doc, dotted, dict, where)
    for name, entry in out.items():
        if not isinstance(entry, dict):
            raise ArtifactError(
                f"{where}/manifest.json: {dotted}.{name} must be an object (edited?)"
            )
    return out


def optional_field(
    doc: Mapping[str, Any], dotted: str, typ: type[T], where: Path | str, default: T
) -> T:
    """:func:`field`, or ``default`` when the entry (or one on the way) is absent.

    An entry on the way that is there but not an object is refused, as by :func:`field`.
    """
    value: Any = doc
    parts = dotted.split(".")
    for i, key in enumerate(parts):
        if not isinstance(value, Mapping):
            field(doc, ".".join(parts[:i]), dict, where)  # there, but not an object: refused
        if key not in value:
            return default
        value = value[key]
    return field(doc, dotted, typ, where)


def inputs(doc: Mapping[str, Any], where: Path | str) -> dict[str, dict[str, Any]]:
    """The manifest's ``inputs`` (absent: empty), each an object; else ArtifactError."""
    return entries(doc, "inputs", where)


def input_path(doc: Mapping[str, Any], name: str, where: Path | str) -> str | None:
    """``inputs.<name>.path`` when it is a non-empty string, else None; a mistyped entry on
    the way is refused in one line."""
    ref = inputs(doc, where).get(name)
    path = ref.get("path") if ref is not None else None
    return path if isinstance(path, str) and path else None
