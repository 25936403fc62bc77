"""Write a rerun ``.rrd`` file of any artifacts, with an explicit blueprint per kind.

The file is written to a temporary name beside the target and renamed into
place, so a viewer never sees half a file; an existing file is replaced only
if it is a rerun recording (a user's other file is refused). ``.rrd`` files carry no
compatibility promise between rerun versions: they are views, regenerated from
artifacts, never the record.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.outdir import check_replaceable_file, starts_with
from cutpipe.viz.rrd_learn import log_aligned_set, log_skill
from cutpipe.viz.rrd_sim import log_simulation
from cutpipe.viz.rrd_stages import log_calibration, log_demo, log_recording

__all__ = ["APPLICATION_ID", "VIEWS", "ViewResult", "entity_root", "write_rrd"]

APPLICATION_ID = "cutpipe"

#: A rerun recording file starts with "RRF" and a format digit (RRF2 since rerun 0.19).
is_rrd = starts_with(b"RRF")

Logger = Callable[[rr.RecordingStream, Artifact, str], rrb.Container]

#: The view of every artifact kind.
VIEWS: dict[str, Logger] = {
    "recording": log_recording,
    "calibration": log_calibration,
    "demo": log_demo,
    "aligned_set": log_aligned_set,
    "skill": log_skill,
    "simulation": log_simulation,
}


@dataclass(frozen=True)
class ViewResult:
    """The written file, its size in bytes and the seconds spent per artifact."""

    path: Path
    bytes: int
    seconds: dict[str, float]


def entity_root(art: Artifact) -> str:
    """The entity path an artifact is logged under: ``/<kind>-<key12>``."""
    return f"/{art.path.name}"


def write_rrd(artifacts: Sequence[Artifact], out: Path) -> ViewResult:
    """Log ``artifacts`` into one recording and save it (with its blueprint) to ``out``.

    Parameters
    ----------
    artifacts : list of Artifact
        Any kinds; each gets its own tab when there are several.
    out : Path
        The ``.rrd`` file; its folder is created.

    Raises
    ------
    ArtifactError
        An artifact of a kind that has no view.
    """
    for art in artifacts:
        if art.kind not in VIEWS:
            raise ArtifactError(f"{art.path}: no view for artifacts of kind {art.kind}")
    out = Path(out)
    check_replaceable_file(out, is_rrd, "rerun recording (.rrd)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4().hex)
    seconds: dict[str, float] = {}
    try:
        # The blueprint needs the logged layout, so log to memory first, then save.
        containers = []
        rec.save(tmp)
        for art in artifacts:
            t0 = time.perf_counter()
            containers.append(VIEWS[art.kind](rec, art, entity_root(art)))
            seconds[str(art.path)] = time.perf_counter() - t0
        root = containers[0] if len(containers) == 1 else rrb.Tabs(*containers)
        rec.send_blueprint(rrb.Blueprint(root, auto_views=False, collapse_panels=False))
        rec.flush()
        rec.disconnect()
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return ViewResult(out, out.stat().st_size, seconds)
