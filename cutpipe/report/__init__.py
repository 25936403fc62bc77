"""cutpipe.report: a static report of an artifact (PNG files and one HTML page, matplotlib).

The pictures are those of the rerun views (:mod:`cutpipe.viz`), drawn from the
same data (:mod:`cutpipe.viz.data`), for readers without a viewer.
"""

from cutpipe.report.page import PAGES, ReportResult, skill_table, write_report

__all__ = ["PAGES", "ReportResult", "skill_table", "write_report"]
