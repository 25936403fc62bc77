"""The synthetic recording generator: sample data and ground truth for accuracy tests.

A seed draws one scene (:func:`make_scene`: cameras, marker mount, tool mass,
centre of mass and sensor bias). :func:`generate_calibration` records the
robot holding the tool in static poses; :func:`generate_demos` records a
person cutting the tissue block several times. Both write the recording in
any container of the data contract (:data:`FORMATS`) and the exact truth
beside it (``<stem>.truth.json`` and ``<stem>.truth.npz``, see
:mod:`cutpipe.synth.truth`). The same seed and parameters give byte-identical
files.
"""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "CalibrationParams": "cutpipe.synth.calibration",
    "generate_calibration": "cutpipe.synth.calibration",
    "DemoParams": "cutpipe.synth.demos",
    "generate_demos": "cutpipe.synth.demos",
    "Scene": "cutpipe.synth.scene",
    "SceneParams": "cutpipe.synth.scene",
    "make_scene": "cutpipe.synth.scene",
    "Progress": "cutpipe.synth.session",
    "truth_paths": "cutpipe.synth.truth",
    "FORMATS": "cutpipe.synth.writers",
    "Stream": "cutpipe.synth.writers",
    "recording_path": "cutpipe.synth.writers",
    "write_recording": "cutpipe.synth.writers",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _HOMES, name)
