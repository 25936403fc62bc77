"""Checks of what an artifact folder holds against its kind's published spec.

The manifest's shape and schema version, an npz's arrays and a table's
columns (:mod:`cutpipe.core.kinds`); the files' hashes are checked by
:mod:`cutpipe.core.verify`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.errors import ArtifactError, SchemaVersionError
from cutpipe.core.kinds import KINDS, READABLE_VERSIONS
from cutpipe.core.spec import KindSpec

__all__ = ["MANIFEST", "check_arrays", "check_manifest", "conform_table", "kind_spec"]

MANIFEST = "manifest.json"


def kind_spec(kind: str, where: str) -> KindSpec:
    spec = KINDS.get(kind)
    if spec is None:
        raise ArtifactError(f"{where}: unknown artifact kind {kind!r}; known: {', '.join(KINDS)}")
    return spec


def check_arrays(arrays: Mapping[str, np.ndarray], spec: KindSpec, name: str, where: str) -> None:
    """Refuse an npz whose arrays miss, or do not fit, the kind's published spec."""
    try:
        nspec = spec.npz_spec(name)
    except KeyError:
        raise ArtifactError(f"{where}: {spec.kind} artifacts have no npz {name!r}") from None
    for a in nspec.arrays:
        if a.name not in arrays:
            if a.optional:
                continue
            raise ArtifactError(f"{where}: npz {name!r} has no array {a.name!r}")
        if (reason := a.check(arrays[a.name], where)) is not None:
            raise ArtifactError(reason)


def conform_table(table: pa.Table, spec: KindSpec, name: str, where: str) -> pa.Table:
    """Select and order the published columns of ``name``, casting where that is lossless.

    Extra columns written by another program are dropped; a missing nullable
    column (added by a later schema version) reads as nulls; any other missing
    column, or one of an incompatible type, is refused, naming it.
    """
    tspec = spec.table(name)
    cols = []
    for f in tspec.fields:
        if f.name not in table.column_names:
            if f.nullable:  # added in a later schema version: null in an older artifact
                cols.append(pa.nulls(table.num_rows, f.type))
                continue
            raise ArtifactError(f"{where}: table {name!r} has no column {f.name!r}")
        col = table.column(f.name)
        if col.type != f.type:
            try:
                col = col.cast(f.type, safe=True)
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as err:
                raise ArtifactError(
                    f"{where}: column {f.name!r} of table {name!r} is {col.type}, expected {f.type}"
                ) from err
        if not f.nullable and col.null_count:
            raise ArtifactError(
                f"{where}: column {f.name!r} of table {name!r} has {col.null_count} null values"
            )
        cols.append(col)
    return pa.Table.from_arrays(cols, schema=tspec.arrow_schema())


#: The manifest's optional entries and the JSON type each must have when present.
_MANIFEST_TYPES: dict[str, tuple[type, str]] = {
    "files": (dict, "an object of file name -> sha256"),
    "tables": (dict, "an object of table name -> {rows, fields}"),
    "npz": (dict, "an object of npz name -> arrays"),
    "inputs": (dict, "an object of input name -> {path, content_hash}"),
    "params": (dict, "an object"),
    "report": (dict, "an object"),
    "key": (str, "a string"),
    "content_hash": (str, "a string"),
    "created": (str, "a string"),
    "cutpipe_version": (str, "a string"),
}


def check_manifest(path: Path, manifest: Any) -> KindSpec:
    where = str(path / MANIFEST)
    if not isinstance(manifest, dict) or "kind" not in manifest:
        raise ArtifactError(f"{where}: not a cutpipe manifest (no 'kind')")
    for key, (typ, what) in _MANIFEST_TYPES.items():
        if key in manifest and not isinstance(manifest[key], typ):
            got = type(manifest[key]).__name__
            raise ArtifactError(f"{where}: '{key}' must be {what}, got a JSON {got}")
    for key in ("files", "tables", "inputs", "npz"):
        for name, entry in manifest.get(key, {}).items():
            want = str if key == "files" else (list if key == "npz" else dict)
            if not isinstance(entry, want):
                raise ArtifactError(
                    f"{where}: '{key}' entry {name!r} must be a JSON {want.__name__}, "
                    f"got {type(entry).__name__}"
                )
    spec = kind_spec(str(manifest["kind"]), where)
    version = manifest.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise ArtifactError(f"{where}: schema_version missing or not an integer")
    if version not in READABLE_VERSIONS[spec.kind]:
        newer = version > spec.version
        raise SchemaVersionError(
            f"{where}: {spec.kind} schema version {version} is "
            + ("newer than this cutpipe reads" if newer else "unknown to this cutpipe")
            + f" (reads {', '.join(map(str, READABLE_VERSIONS[spec.kind]))})"
            + ("; upgrade cutpipe" if newer else "")
        )
    return spec
