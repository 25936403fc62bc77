"""Write a rerun ``.rrd`` file of any artifacts, with an explicit blueprint per kind.

The file is written to a temporary name beside the target and renamed into
place, so a viewer never sees half a file; an existing file is replaced only
if the ledger beside it says view wrote it (:mod:`cutpipe.core.outdir`). ``.rrd`` files carry no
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
from cutpipe.core.outdir import check_replaceable_file, record_output
from cutpipe.core.tmpfiles import sweep_own_temporaries, temp_path
from cutpipe.viz.rrd_learn import log_aligned_set, log_skill
from cutpipe.viz.rrd_sim import log_simulation
from cutpipe.viz.rrd_stages import log_calibration, log_demo, log_recording

__all__ = ["APPLICATION_ID", "VIEWS", "ViewResult", "entity_root", "write_rrd"]

APPLICATION_ID = "cutpipe"

#: What the ledger beside an output calls a recording view wrote (cutpipe.core.outdir).
RRD = "rerun recording (.rrd)"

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
    check_replaceable_file(out, RRD, "-o")
    sweep_own_temporaries(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(out)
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
        record_output(out, RRD)
    finally:
        if tmp.exists():
            tmp.unlink()
    return ViewResult(out, out.stat().st_size, seconds)
