"""cutpipe.report: a static report of an artifact (PNG files and one HTML page, matplotlib).

The pictures are those of the rerun views (:mod:`cutpipe.viz`), drawn from the
same data (:mod:`cutpipe.viz.data`), for readers without a viewer.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "PAGES": "cutpipe.report.page",
    "ReportResult": "cutpipe.report.page",
    "skill_table": "cutpipe.report.page",
    "write_report": "cutpipe.report.page",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_HOMES[name]), name)
