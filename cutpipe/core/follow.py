"""Following an artifact's inputs by path, verified: the recorded content hash, inside the store.

A manifest's ``inputs.<name>`` records the path an input was read from and its
content hash. A command that reads that input again (``export`` the demos of an
aligned set, ``view``/``report`` the demos behind an aligned set or a skill)
goes through :func:`find_input`: the input is looked for in the reading
artifact's own store (beside it, under the recorded folder name; at the recorded
path; by content hash among the store's artifacts of that kind), and what is
found must be an artifact of that store whose recomputed content hash is the
recorded one. Anything else is refused, naming both the reading artifact and
what its manifest pointed at: a path outside the store is never read.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from cutpipe.core.artifacts import MANIFEST, Artifact, open_artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.fields import field

__all__ = ["find_input"]


def _store_of(art: Artifact) -> Path:
    return Path(os.path.realpath(art.path)).parent


def find_input(art: Artifact, name: str, kind: str) -> Artifact | None:
    """The input ``name`` of ``art`` (an artifact of ``kind``), verified; None if absent.

    Raises
    ------
    ArtifactError
        The manifest's entry is malformed; or what it leads to lies outside
        ``art``'s store, or has another content hash than the one recorded.
    """
    path = Path(field(art.manifest, f"inputs.{name}.path", str, art.path))
    want = field(art.manifest, f"inputs.{name}.content_hash", str, art.path)
    store = _store_of(art)
    for cand in (store / path.name, path):
        if not (cand / MANIFEST).is_file():
            continue
        if Path(os.path.realpath(cand)).parent != store:
            raise ArtifactError(
                f"{art.path}: input {name} names {cand}, outside the store {store}; "
                "refused: copy that artifact into the store"
            )
        return _checked(art, name, open_artifact(cand, kind), want)
    for cand in sorted(store.glob(f"{kind}-*")):
        try:
            claimed = json.loads((cand / MANIFEST).read_text()).get("content_hash")
        except (OSError, ValueError, AttributeError, RecursionError):
            continue
        if claimed == want:
            return _checked(art, name, open_artifact(cand, kind), want)
    return None


def _checked(art: Artifact, name: str, found: Artifact, want: str) -> Artifact:
    if found.content_hash != want:
        raise ArtifactError(
            f"{art.path}: input {name} is {found.path}, whose content hash "
            f"{found.content_hash[:16]} is not the recorded {want[:16]}; refused"
        )
    return found
