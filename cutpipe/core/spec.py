"""The types of the published schemas: fields, tables, npz arrays, kinds.

:mod:`cutpipe.core.kinds` declares every artifact kind with them;
:mod:`cutpipe.core.schemas` writes them out as ``schemas/``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pyarrow as pa

__all__ = ["F64", "I32", "I64", "STR", "ArraySpec", "Field", "KindSpec", "NpzSpec", "TableSpec"]


@dataclass(frozen=True)
class Field:
    """One column of a table: Arrow type, unit and frame (``""`` when not applicable)."""

    name: str
    type: pa.DataType
    unit: str = ""
    frame: str = ""
    doc: str = ""
    nullable: bool = False

    def describe(self) -> dict[str, Any]:
        """The field as the manifest and ``schemas/`` publish it."""
        return {
            "name": self.name,
            "dtype": str(self.type),
            "unit": self.unit,
            "frame": self.frame,
            "doc": self.doc,
            "nullable": self.nullable,
        }


@dataclass(frozen=True)
class TableSpec:
    """A table of an artifact: its name (file ``<name>.parquet``) and fields."""

    name: str
    fields: tuple[Field, ...]
    doc: str = ""
    optional: bool = False

    def arrow_schema(self) -> pa.Schema:
        """The Arrow schema a table of this spec is written with."""
        return pa.schema([pa.field(f.name, f.type, nullable=f.nullable) for f in self.fields])

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "doc": self.doc,
            "optional": self.optional,
            "fields": [f.describe() for f in self.fields],
        }


@dataclass(frozen=True)
class ArraySpec:
    """One array of an npz file: dtype, shape (-1 = any length), unit and frame."""

    name: str
    dtype: str
    shape: tuple[int, ...]
    unit: str = ""
    frame: str = ""
    doc: str = ""
    optional: bool = False

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "dtype": self.dtype,
            "shape": list(self.shape),
            "unit": self.unit,
            "frame": self.frame,
            "doc": self.doc,
            "optional": self.optional,
        }

    def check(self, a: Any, where: str) -> str | None:
        """None if ``a`` fits this spec, else the reason it does not."""
        if str(a.dtype) != self.dtype:
            return f"{where}: array {self.name!r} is {a.dtype}, expected {self.dtype}"
        if len(a.shape) != len(self.shape) or any(
            want not in (-1, got) for want, got in zip(self.shape, a.shape, strict=True)
        ):
            return f"{where}: array {self.name!r} has shape {a.shape}, expected {self.shape}"
        return None


@dataclass(frozen=True)
class NpzSpec:
    """An npz file of an artifact (``<name>.npz``) and its arrays."""

    name: str
    arrays: tuple[ArraySpec, ...]
    doc: str = ""

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "doc": self.doc, "arrays": [a.describe() for a in self.arrays]}


@dataclass(frozen=True)
class KindSpec:
    """An artifact kind at one schema version."""

    kind: str
    version: int
    tables: tuple[TableSpec, ...]
    doc: str = ""
    npz: tuple[NpzSpec, ...] = ()

    def npz_spec(self, name: str) -> NpzSpec:
        for n in self.npz:
            if n.name == name:
                return n
        raise KeyError(name)

    def table(self, name: str) -> TableSpec:
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)

    def describe(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "schema_version": self.version,
            "doc": self.doc,
            "tables": [t.describe() for t in self.tables],
            "npz": [n.describe() for n in self.npz],
        }


F64 = pa.float64()
I64 = pa.int64()
I32 = pa.int32()
STR = pa.string()
