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

from cutpipe.synth.calibration import CalibrationParams, generate_calibration
from cutpipe.synth.demos import DemoParams, generate_demos
from cutpipe.synth.scene import Scene, SceneParams, make_scene
from cutpipe.synth.session import Progress
from cutpipe.synth.truth import truth_paths
from cutpipe.synth.writers import FORMATS, Stream, recording_path, write_recording

__all__ = [
    "FORMATS",
    "CalibrationParams",
    "DemoParams",
    "Progress",
    "Scene",
    "SceneParams",
    "Stream",
    "generate_calibration",
    "generate_demos",
    "make_scene",
    "recording_path",
    "truth_paths",
    "write_recording",
]
