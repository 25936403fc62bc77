"""The published schemas of every artifact kind: the files of ``schemas/``.

The kinds are declared in :mod:`cutpipe.core.kinds` with the types of
:mod:`cutpipe.core.spec`; this module writes them out as JSON (one file per
kind and version) with the manifest's JSON Schema. ``schemas/`` in the
repository is generated from it (``make schemas``) and a test fails when the
two drift apart.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from cutpipe.core.kinds import KINDS, OLDER_SPECS

__all__ = ["generate_schema_files", "manifest_json_schema"]


def manifest_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of ``manifest.json``, common to every kind."""
    sha = {"type": "string", "pattern": "^[0-9a-f]{64}$"}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "cutpipe/manifest.schema.json",
        "title": "cutpipe artifact manifest",
        "type": "object",
        "required": [
            "kind",
            "schema_version",
            "cutpipe_version",
            "created",
            "key",
            "content_hash",
            "params",
            "inputs",
            "files",
            "tables",
            "report",
        ],
        "properties": {
            "kind": {"enum": sorted(KINDS)},
            "schema_version": {"type": "integer", "minimum": 1},
            "cutpipe_version": {"type": "string"},
            "created": {"type": "string", "description": "UTC, ISO 8601"},
            "key": {**sha, "description": "hash of kind, version, params and input hashes"},
            "content_hash": {
                **sha,
                "description": "hash of the data files and of the manifest's inputs, "
                "params and report: sha256 of the JSON (sorted keys, no whitespace) of "
                "{files, inputs: {name: content_hash}, params, report}; with no "
                "content_hash_covers (another program's manifest) of the JSON of 'files' "
                "alone; recomputed and compared on every read",
            },
            "content_hash_covers": {
                "type": "array",
                "items": {"enum": ["inputs", "params", "report"]},
                "description": "the manifest fields content_hash covers besides 'files'",
            },
            "timing": {
                "type": "object",
                "description": "wall-clock seconds of parts of the stage; not hashed, "
                "never read by a computation",
            },
            "params": {"type": "object"},
            "inputs": {
                "type": "object",
                "description": "name -> {path, content_hash}",
                "additionalProperties": {
                    "type": "object",
                    "required": ["content_hash"],
                    "properties": {"path": {"type": "string"}, "content_hash": sha},
                },
            },
            "files": {
                "type": "object",
                "description": "data file name -> sha256 of its bytes",
                "additionalProperties": sha,
            },
            "tables": {
                "type": "object",
                "description": "table name -> {rows, fields: [{name, dtype, unit, frame}]}",
            },
            "npz": {
                "type": "object",
                "description": "npz name -> [{name, dtype, shape, unit, frame}]",
            },
            "report": {"type": "object", "description": "counts and figures of the run"},
        },
    }


def generate_schema_files() -> dict[str, str]:
    """File name -> text of every file in ``schemas/``."""
    files = {"manifest.schema.json": manifest_json_schema()}
    for spec in (*KINDS.values(), *OLDER_SPECS):
        files[f"{spec.kind}.v{spec.version}.json"] = spec.describe()
    return {name: json.dumps(obj, indent=2, sort_keys=True) + "\n" for name, obj in files.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description="Write or check the published schemas.")
    parser.add_argument("--write", type=Path, help="folder to write the schema files into")
    args = parser.parse_args()
    out: Path = args.write or Path("schemas")
    out.mkdir(parents=True, exist_ok=True)
    for name, text in generate_schema_files().items():
        (out / name).write_text(text)


if __name__ == "__main__":
    main()
