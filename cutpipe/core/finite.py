"""Finite or refused: npz members size-checked before they inflate, floats checked for NaN/inf.

An npz is a zip: a member's declared size bounds what inflating it can produce
(``zipfile`` stops there and checks the CRC), and the ``.npy`` header gives the
array's shape and dtype. :func:`read_npz` refuses a file whose members declare
more than the kind's bound (:data:`NPZ_MAX_BYTES`), or whose header claims an
array larger than its member, before anything is inflated.

The kinds whose every value feeds a robot or a fit (:data:`FINITE_KINDS`) hold
no NaN or infinity in any float array or table column: :func:`check_finite_arrays`
and :func:`check_finite_table` refuse the first one, naming the file, the array
or column and the index. Recordings (a failed marker detection is NaN) and
simulations (a metric of a run that did not cut is null) are not in the list.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from cutpipe.core.errors import ArtifactError

__all__ = [
    "FINITE_KINDS",
    "NPZ_MAX_BYTES",
    "check_finite_arrays",
    "check_finite_table",
    "read_npz",
]

#: The kinds that must hold finite values only.
FINITE_KINDS = frozenset({"skill", "demo", "aligned_set", "calibration"})
_MIB = 1 << 20
#: The most an npz of a kind may inflate to, bytes (cutpipe's own are below 1 MiB).
NPZ_MAX_BYTES: dict[str, int] = {"calibration": 16 * _MIB, "skill": 256 * _MIB}
#: The bound of a kind not listed.
NPZ_DEFAULT_MAX_BYTES = 256 * _MIB


def _header(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> tuple[tuple[int, ...], np.dtype[Any]]:
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        else:
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
    return tuple(int(n) for n in shape), dtype


def read_npz(file: Path, kind: str) -> dict[str, np.ndarray]:
    """The arrays of an npz file; sizes checked before inflating, never pickles.

    Parameters
    ----------
    file : the npz file
    kind : the artifact kind (its bound in :data:`NPZ_MAX_BYTES`)
    """
    bound = NPZ_MAX_BYTES.get(kind, NPZ_DEFAULT_MAX_BYTES)
    try:
        with zipfile.ZipFile(file) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            if total > bound:
                raise ArtifactError(
                    f"{file}: members inflate to {total} bytes, over the {kind} bound of "
                    f"{bound} bytes; refused (a damaged or hostile file)"
                )
            for info in infos:
                shape, dtype = _header(zf, info)
                if int(np.prod(shape, dtype=np.float64)) * dtype.itemsize > info.file_size:
                    raise ArtifactError(
                        f"{file}: member {info.filename} claims shape {shape}, larger than "
                        f"its {info.file_size} bytes; refused"
                    )
        with np.load(file, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        if isinstance(err, ArtifactError):
            raise
        reason = "object arrays" if "pickle" in str(err) else str(err).splitlines()[0][:80]
        raise ArtifactError(f"{file}: unreadable npz ({reason}); arrays must be numeric") from err


def _index(bad: np.ndarray) -> str:
    return ", ".join(str(int(i)) for i in np.argwhere(bad)[0])


def check_finite_arrays(arrays: dict[str, np.ndarray], where: str) -> None:
    """Refuse the first array holding a NaN or an infinity, naming it and the index."""
    for name in sorted(arrays):
        a = arrays[name]
        if a.dtype.kind not in "fc":
            continue
        bad = ~np.isfinite(a)
        if bad.any():
            at = f" at [{_index(bad)}]" if a.ndim else ""
            raise ArtifactError(
                f"{where}: array {name!r} holds {a[bad].flat[0]}{at}; "
                "a skill, demo, aligned set or calibration is finite: recompute it"
            )


def check_finite_table(table: pa.Table, name: str, where: str) -> None:
    """Refuse the first float column holding a NaN or an infinity (nulls aside), naming the row."""
    for field in table.schema:
        if not pa.types.is_floating(field.type):
            continue
        col = table.column(field.name)
        bad = pc.invert(pc.fill_null(pc.is_finite(col), True))
        if pc.any(bad).as_py():
            row = pc.index(bad, True).as_py()
            raise ArtifactError(
                f"{where}: column {field.name!r} of table {name!r} holds "
                f"{col[row].as_py()} at row {row}; recompute the artifact"
            )
