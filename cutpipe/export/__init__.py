"""cutpipe.export: the fused, compensated, synchronised demos as a LeRobot v3.0 dataset.

The pure parts (resampling, statistics, the LeRobot layout) import no video
library; :func:`run_export` (the writer) needs PyAV, imported with it.
"""

from cutpipe.export.episodes import ACTION_NAMES, STATE_NAMES, Episode, resample_demo
from cutpipe.export.errors import ExportError
from cutpipe.export.params import CODECS, ExportParams

__all__ = [
    "ACTION_NAMES",
    "CODECS",
    "STATE_NAMES",
    "Episode",
    "ExportError",
    "ExportParams",
    "resample_demo",
]
