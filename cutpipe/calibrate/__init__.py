"""cutpipe.calibrate: eye-to-hand calibration of both cameras and F/T gravity identification.

``calibrate`` is the stage function (recording artifact -> calibration
artifact data), ``run_calibrate`` its runner, ``summarize`` the summary that
``cutpipe inspect CAL --json`` prints.
"""

from cutpipe.calibrate.gravity import GravityResult, identify_gravity
from cutpipe.calibrate.handeye import CLOSED_FORMS, HandEyeResult, calibrate_hand_eye
from cutpipe.calibrate.params import CalibrateParams, calibrate_params
from cutpipe.calibrate.run import run_calibrate
from cutpipe.calibrate.stage import ONLY, calibrate
from cutpipe.calibrate.static import StaticWindow, find_static_windows
from cutpipe.calibrate.summary import SUMMARY_KEYS, summarize

__all__ = [
    "CLOSED_FORMS",
    "ONLY",
    "SUMMARY_KEYS",
    "CalibrateParams",
    "GravityResult",
    "HandEyeResult",
    "StaticWindow",
    "calibrate",
    "calibrate_hand_eye",
    "calibrate_params",
    "find_static_windows",
    "identify_gravity",
    "run_calibrate",
    "summarize",
]
