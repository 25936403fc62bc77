"""The runner of the ingest stage: hash the recording, reuse or compute, write.

Every stage package has one such ``run.py``: hash the inputs, derive the key
from kind, parameters and input hashes, reuse the artifact of that key if the
store has it, otherwise compute (the pure ``stage.py``) and write atomically.
The CLI and ``cutpipe run`` call runners; stages never call back up here.
"""

from __future__ import annotations

from pathlib import Path

from cutpipe.core.artifacts import Artifact, InputRef, Store
from cutpipe.core.config import Config
from cutpipe.core.errors import IngestError
from cutpipe.ingest.stage import Detector, Progress, ingest_params, ingest_recording

__all__ = ["run_ingest"]


def run_ingest(
    store: Store,
    recording: Path,
    config: Config,
    progress: Progress | None = None,
    detect: Detector | None = None,
) -> tuple[Artifact, bool]:
    """Ingest ``recording`` into ``store`` unless the same recording and params are there.

    ``detect`` replaces the local detector (see :data:`~cutpipe.ingest.stage.Detector`).

    Returns
    -------
    artifact, skipped
    """
    if not recording.exists():
        raise IngestError(f"{recording}: no such file or directory")
    ref = InputRef.of_file(recording)
    return store.run(
        "recording",
        ingest_params(config),
        {"recording": ref},
        lambda: ingest_recording(recording, config, progress, detect),
    )
