"""The artifact store: versioned, content-addressed, atomically written folders.

An artifact is a folder ``<store>/<kind>-<key16>/`` holding its tables
(``<table>.parquet``) or arrays (``<name>.npz``) and ``manifest.json``. The
*key* hashes the kind, its schema version, the parameters, the content
hashes of the inputs and the fingerprint of the code that computes the kind
(:mod:`cutpipe.core.fingerprint`), so the same inputs, parameters and code
find the same folder and the work is skipped. The *content hash* hashes the data files, so a
consumer can name exactly what it read.

Writes go to a hidden temporary folder inside the store and are renamed into
place at the end: a failed run leaves nothing behind, and an artifact that
already exists is never overwritten (two parallel jobs that compute the same
key both finish; the first rename wins, the second result is dropped).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import uuid
import zipfile
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import cutpipe
from cutpipe.core.conform import (
    MANIFEST,
    check_arrays,
    check_manifest,
    conform_table,
    kind_spec,
)
from cutpipe.core.errors import ArtifactError, library_reason
from cutpipe.core.fingerprint import code_fingerprint
from cutpipe.core.finite import FINITE_KINDS, check_finite_arrays, check_finite_table, read_npz
from cutpipe.core.npz import npz_bytes
from cutpipe.core.outdir import check_store_root
from cutpipe.core.spec import KindSpec
from cutpipe.core.sweep import OWNER, sweep_dead_writes, write_owner
from cutpipe.core.verify import DATA_SUFFIXES, data_file_hashes, hash_path, verified_files

__all__ = [
    "MANIFEST",
    "Artifact",
    "ArtifactData",
    "InputRef",
    "DATA_SUFFIXES",
    "HASHED_FIELDS",
    "Store",
    "artifacts_written",
    "canonical_json",
    "hash_path",
    "open_artifact",
]


_WRITTEN = [0]


def artifacts_written() -> int:
    """How many artifacts this process has written (completed and renamed into place)."""
    return _WRITTEN[0]


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no whitespace: the form that is hashed."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


@dataclass(frozen=True)
class InputRef:
    """An input of a stage: where it was read from and the hash of its content."""

    path: str
    content_hash: str

    @classmethod
    def of_file(cls, path: Path) -> InputRef:
        return cls(str(path), hash_path(path))


@dataclass
class ArtifactData:
    """What a stage returns: the data of one artifact, before it is written."""

    kind: str
    tables: dict[str, pa.Table] = field(default_factory=dict)
    arrays: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)
    #: Wall-clock figures (seconds a part took): in the manifest for people to read, outside
    #: the content hash, never read by a computation.
    timing: dict[str, Any] = field(default_factory=dict)


#: The manifest fields the content hash covers besides the data files' digests. A later
#: stage reads results only from the data files and these (docs/data-safety.md).
HASHED_FIELDS = ("inputs", "params", "report")


def _key(kind: str, params: Mapping[str, Any], inputs: Mapping[str, InputRef]) -> str:
    spec = kind_spec(kind, "store")
    blob = canonical_json(
        {
            "kind": kind,
            "schema_version": spec.version,
            "cutpipe_version": cutpipe.__version__,
            "params": params,
            "inputs": {name: ref.content_hash for name, ref in sorted(inputs.items())},
            "code": code_fingerprint(kind),
        }
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def _write_parquet(table: pa.Table, path: Path) -> None:
    # Dictionary-encode strings only: on float columns it costs 4x the write time for nothing.
    strings = [f.name for f in table.schema if pa.types.is_string(f.type)]
    pq.write_table(table, path, compression="zstd", use_dictionary=strings or False)


def _write_npz(arrays: Mapping[str, np.ndarray], path: Path) -> None:
    path.write_bytes(npz_bytes(arrays))


class Artifact:
    """A written artifact, opened for reading; its manifest already checked."""

    def __init__(self, path: Path, manifest: dict[str, Any], spec: KindSpec) -> None:
        self.path = path
        self.manifest = manifest
        self.spec = spec
        #: The manifest gave no ``files`` or no ``content_hash``: hashed on opening.
        self.hashed_here = False

    @property
    def kind(self) -> str:
        return str(self.manifest["kind"])

    @property
    def content_hash(self) -> str:
        return str(self.manifest["content_hash"])

    @property
    def report(self) -> dict[str, Any]:
        return dict(self.manifest.get("report", {}))

    def has_table(self, name: str) -> bool:
        return (self.path / f"{name}.parquet").is_file()

    def table(self, name: str) -> pa.Table:
        """Read a table and check it against the kind's published field list."""
        file = self.path / f"{name}.parquet"
        if not file.is_file():
            raise ArtifactError(f"{self.path}: {self.kind} artifact has no table {name!r}")
        try:
            # ParquetFile, not read_table: the dataset API read_table goes through imports
            # pandas (1-2 s of start-up for `cutpipe inspect`); one file reads the same.
            with pq.ParquetFile(file) as pf:
                table = pf.read()
        except (OSError, pa.ArrowException) as err:
            raise ArtifactError(
                f"{file}: unreadable Parquet table ({library_reason(err)})"
            ) from err
        table = conform_table(table, self.spec, name, str(file))
        if self.spec.kind in FINITE_KINDS:
            check_finite_table(table, name, str(file))
        return table

    def arrays(self, name: str) -> dict[str, np.ndarray]:
        """Read an npz file (never with pickles) and check it against the kind's spec."""
        file = self.path / f"{name}.npz"
        if not file.is_file():
            raise ArtifactError(f"{self.path}: {self.kind} artifact has no arrays {name!r}")
        if not zipfile.is_zipfile(file):
            raise ArtifactError(
                f"{file}: not an npz (a zip of .npy arrays); write it with numpy.savez"
            )
        arrays = read_npz(file, self.spec.kind)
        check_arrays(arrays, self.spec, name, str(file))
        if self.spec.kind in FINITE_KINDS:
            check_finite_arrays(arrays, str(file))
        return arrays

    def check_values(self) -> None:
        """Read every table and npz of the kind's spec present, refusing any value that fails."""
        for t in self.spec.tables:
            if self.has_table(t.name):
                self.table(t.name)
        for n in self.spec.npz:
            if (self.path / f"{n.name}.npz").is_file():
                self.arrays(n.name)


def open_artifact(
    path: Path, kind: str | Collection[str] | None = None, *, values: bool = True
) -> Artifact:
    """Open an artifact folder, check its manifest, schema version, file hashes and values.

    Parameters
    ----------
    path : the artifact folder (or its ``manifest.json``)
    kind : the kind(s) the caller accepts; ``None`` accepts any known kind
    values : read every table and npz of a kind of :data:`FINITE_KINDS` now and refuse
        a non-finite value (``False``: only ``inspect``, which reports it instead)
    """
    path = Path(path)
    if path.name == MANIFEST:
        path = path.parent
    mfile = path / MANIFEST
    if not mfile.is_file():
        raise ArtifactError(f"{path}: not an artifact (no {MANIFEST})")
    try:
        manifest = json.loads(mfile.read_text())
    except (OSError, ValueError) as err:
        raise ArtifactError(f"{mfile}: unreadable manifest ({library_reason(err)})") from err
    spec = check_manifest(path, manifest)
    if kind is not None:
        kinds = {kind} if isinstance(kind, str) else set(kind)
        if spec.kind not in kinds:
            raise ArtifactError(
                f"{path}: expected an artifact of kind {' or '.join(sorted(kinds))}, "
                f"got {spec.kind}"
            )
    files = verified_files(path, manifest, MANIFEST)
    try:
        content = _content_hash(files, manifest)
    except ArtifactError as err:
        raise ArtifactError(f"{mfile}: {err}") from None
    covers = manifest.get("content_hash_covers")
    if "content_hash" in manifest:
        # a manifest without content_hash_covers (another program's, or an older cutpipe's)
        # hashes its data files alone; it is read, never reused as a cached result, and its
        # content hash is recomputed over its fields all the same
        want = content if covers is not None else _content_hash(files, None)
        if covers not in (None, list(HASHED_FIELDS)) or manifest["content_hash"] != want:
            raise ArtifactError(
                f"{path}: the manifest's content_hash does not match its data files and its "
                f"{', '.join(HASHED_FIELDS)} (modified?)"
            )
    # A manifest written by another program may give only kind and schema version.
    hashed_here = "content_hash" not in manifest or "files" not in manifest or covers is None
    manifest["content_hash"] = content
    art = Artifact(path, manifest, spec)
    art.hashed_here = hashed_here
    if values and spec.kind in FINITE_KINDS:
        art.check_values()  # finite or refused, before any stage or robot sees a value
    return art


def _content_hash(files: Mapping[str, str], manifest: Mapping[str, Any] | None) -> str:
    """sha256 of the data files' digests and the manifest's :data:`HASHED_FIELDS` (the
    inputs by their content hashes alone: a path is where a file was, not what it held);
    ``manifest=None``: of the digests alone (another program's minimal manifest)."""
    if manifest is None:
        return hashlib.sha256(canonical_json(dict(files)).encode()).hexdigest()
    inputs = manifest.get("inputs", {})
    whole = {
        "files": dict(files),
        "inputs": {
            str(n): (ref.get("content_hash") if isinstance(ref, dict) else ref)
            for n, ref in (inputs.items() if isinstance(inputs, dict) else ())
        },
        "params": manifest.get("params", {}),
        "report": manifest.get("report", {}),
    }
    try:
        blob = canonical_json(whole)
    except (TypeError, ValueError) as err:
        raise ArtifactError(f"manifest fields that cannot be hashed ({err})") from err
    return hashlib.sha256(blob.encode()).hexdigest()


class Store:
    """A folder of artifacts (the ``--out DIR`` of every command)."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        check_store_root(self.root)
        #: The temporary folders of dead writers removed on opening (:mod:`cutpipe.core.sweep`).
        self.swept = sweep_dead_writes(self.root)

    def artifact_paths(self) -> list[Path]:
        """The artifact folders of the store, sorted (hidden temporary and lock folders aside)."""
        if not self.root.is_dir():
            return []
        return sorted(p for p in self.root.iterdir() if p.is_dir() and not p.name.startswith("."))

    def path_for(self, kind: str, key: str) -> Path:
        return self.root / f"{kind}-{key[:16]}"

    def lookup(self, kind: str, key: str) -> Artifact | None:
        """The artifact of this key if it exists and is intact, else None."""
        path = self.path_for(kind, key)
        if not (path / MANIFEST).is_file():
            return None
        try:
            art = open_artifact(path, kind)
        except ArtifactError:
            return None
        # Only a complete manifest (as this store writes) is reused under its key.
        return art if art.manifest.get("key") == key and not art.hashed_here else None

    def run(
        self,
        kind: str,
        params: Mapping[str, Any],
        inputs: Mapping[str, InputRef],
        compute: Callable[[], ArtifactData],
    ) -> tuple[Artifact, bool]:
        """Return the artifact of (kind, params, inputs), computing it only if absent.

        Returns
        -------
        artifact, skipped : skipped is True when an existing artifact was reused
        """
        key = _key(kind, params, inputs)
        found = self.lookup(kind, key)
        if found is not None:
            return found, True
        # One job computes a key at a time: a second job (make -j) waits, then reuses it.
        with self._key_lock(kind, key):
            found = self.lookup(kind, key)
            if found is not None:
                return found, True
            # One BLAS/OpenMP thread inside every stage's numerics: a parallel reduction's
            # order changes the last bits, and a fit can follow them (docs/data-safety.md).
            from threadpoolctl import threadpool_limits

            with threadpool_limits(limits=1):
                data = compute()
            if data.kind != kind:
                raise TypeError(f"stage returned a {data.kind} artifact, expected {kind}")
            return self.write(data, key=key, params=params, inputs=inputs), False

    @contextlib.contextmanager
    def _key_lock(self, kind: str, key: str) -> Iterator[None]:
        """A lock per key that holds on shared storage (:mod:`cutpipe.core.locks`, no flock).

        A holder that died (its pid gone on this host, or no heartbeat for the
        stale timeout) is broken, and its temporary folders on this host removed.
        """
        import socket

        from cutpipe.core.locks import LockFile

        locks = self.root / ".locks"
        locks.mkdir(parents=True, exist_ok=True)
        with LockFile(locks / f"{kind}-{key[:16]}.lock") as lock:
            for dead in lock.broken:
                if dead.host == socket.gethostname():
                    for tmp in self.root.glob(f".tmp-{kind}-{dead.pid}-*"):
                        shutil.rmtree(tmp, ignore_errors=True)
            yield

    def write(
        self,
        data: ArtifactData,
        *,
        key: str,
        params: Mapping[str, Any],
        inputs: Mapping[str, InputRef],
    ) -> Artifact:
        """Write ``data`` atomically; an existing artifact of the same key is kept."""
        spec = kind_spec(data.kind, str(self.root))
        final = self.path_for(data.kind, key)
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.root / f".tmp-{data.kind}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
        write_owner(tmp)
        try:
            tables: dict[str, Any] = {}
            for name, table in sorted(data.tables.items()):
                table = conform_table(table, spec, name, f"{data.kind} table {name!r}")
                if data.kind in FINITE_KINDS:
                    check_finite_table(table, name, f"{data.kind} table {name!r}")
                _write_parquet(table, tmp / f"{name}.parquet")
                tables[name] = {
                    "rows": table.num_rows,
                    "fields": [f.describe() for f in spec.table(name).fields],
                }
            npz: dict[str, Any] = {}
            for name, arrays in sorted(data.arrays.items()):
                _write_npz(arrays, tmp / f"{name}.npz")
                check_arrays(arrays, spec, name, f"{data.kind} npz {name!r}")
                if data.kind in FINITE_KINDS:
                    check_finite_arrays(dict(arrays), f"{data.kind} npz {name!r}")
                npz[name] = [a.describe() for a in spec.npz_spec(name).arrays if a.name in arrays]
            files = data_file_hashes(tmp)
            manifest: dict[str, Any] = {
                "kind": data.kind,
                "schema_version": spec.version,
                "cutpipe_version": cutpipe.__version__,
                "created": datetime.now(UTC).isoformat(timespec="seconds"),
                "key": key,
                "params": dict(params),
                "inputs": {n: vars(ref) for n, ref in sorted(inputs.items())},
                "files": files,
                "tables": tables,
                "npz": npz,
                "report": data.report,
                "timing": data.timing,
                "content_hash_covers": list(HASHED_FIELDS),
            }
            # the hash of the manifest as it reads back (JSON: tuples become lists)
            manifest = json.loads(json.dumps(manifest, allow_nan=False))
            manifest["content_hash"] = _content_hash(files, manifest)
            text = json.dumps(manifest, indent=2, sort_keys=True, allow_nan=False) + "\n"
            (tmp / MANIFEST).write_text(text)
            (tmp / OWNER).unlink()
            for p in tmp.iterdir():
                with p.open("rb") as fh:
                    os.fsync(fh.fileno())
            if final.exists() and self.lookup(data.kind, key) is None:
                # A damaged folder of this key (not an intact artifact): set it aside.
                final.rename(final.with_name(f".damaged-{final.name}-{uuid.uuid4().hex[:8]}"))
            try:
                os.rename(tmp, final)
                _WRITTEN[0] += 1
            except OSError:
                if not (final / MANIFEST).is_file():
                    raise
                # Another job wrote the same key first: keep its artifact.
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
        with contextlib.suppress(OSError):
            _fsync_dir(self.root)
        return open_artifact(final, data.kind)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
