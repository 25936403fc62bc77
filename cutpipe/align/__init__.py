"""cutpipe.align: fused tool pose, compensated wrench, DTW alignment of the demos."""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "AlignError": "cutpipe.align.errors",
    "AlignParams": "cutpipe.align.params",
    "align_params": "cutpipe.align.params",
    "load_calibration": "cutpipe.align.run",
    "run_align": "cutpipe.align.run",
    "align_demo": "cutpipe.align.stage",
    "align_set": "cutpipe.align.stage",
    "check_recording": "cutpipe.align.stage",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _HOMES, name)
