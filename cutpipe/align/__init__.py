"""cutpipe.align: fused tool pose, compensated wrench, DTW alignment of the demos."""

from cutpipe.align.errors import AlignError
from cutpipe.align.params import AlignParams, align_params
from cutpipe.align.run import load_calibration, run_align
from cutpipe.align.stage import align_demo, align_set, check_recording

__all__ = [
    "AlignError",
    "AlignParams",
    "align_demo",
    "align_params",
    "align_set",
    "check_recording",
    "load_calibration",
    "run_align",
]
