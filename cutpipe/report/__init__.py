"""cutpipe.report: a static report of an artifact (PNG files and one HTML page, matplotlib).

The pictures are those of the rerun views (:mod:`cutpipe.viz`), drawn from the
same data (:mod:`cutpipe.viz.data`), for readers without a viewer.
"""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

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
    return lazy_attribute(__name__, _HOMES, name)
