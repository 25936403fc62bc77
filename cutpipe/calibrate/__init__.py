"""cutpipe.calibrate: eye-to-hand calibration of both cameras and F/T gravity identification.

``calibrate`` is the stage function (recording artifact -> calibration
artifact data), ``run_calibrate`` its runner, ``summarize`` the summary that
``cutpipe inspect CAL --json`` prints.
"""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "GravityResult": "cutpipe.calibrate.gravity",
    "identify_gravity": "cutpipe.calibrate.gravity",
    "CLOSED_FORMS": "cutpipe.calibrate.handeye",
    "HandEyeResult": "cutpipe.calibrate.handeye",
    "calibrate_hand_eye": "cutpipe.calibrate.handeye",
    "CalibrateParams": "cutpipe.calibrate.params",
    "calibrate_params": "cutpipe.calibrate.params",
    "run_calibrate": "cutpipe.calibrate.run",
    "ONLY": "cutpipe.calibrate.stage",
    "calibrate": "cutpipe.calibrate.stage",
    "StaticWindow": "cutpipe.calibrate.static",
    "find_static_windows": "cutpipe.calibrate.static",
    "SUMMARY_KEYS": "cutpipe.calibrate.summary",
    "summarize": "cutpipe.calibrate.summary",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _HOMES, name)
