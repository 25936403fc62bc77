"""cutpipe.viz: rerun views of every artifact kind (``cutpipe view``).

:func:`write_rrd` logs artifacts into one ``.rrd`` file with an explicit
blueprint per kind; :mod:`cutpipe.viz.data` and :mod:`cutpipe.viz.learn_data`
read out what is drawn, shared with the matplotlib report (:mod:`cutpipe.report`).
"""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "APPLICATION_ID": "cutpipe.viz.view",
    "VIEWS": "cutpipe.viz.view",
    "ViewResult": "cutpipe.viz.view",
    "entity_root": "cutpipe.viz.view",
    "write_rrd": "cutpipe.viz.view",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _HOMES, name)
