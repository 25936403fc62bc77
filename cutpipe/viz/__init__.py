"""cutpipe.viz: rerun views of every artifact kind (``cutpipe view``).

:func:`write_rrd` logs artifacts into one ``.rrd`` file with an explicit
blueprint per kind; :mod:`cutpipe.viz.data` and :mod:`cutpipe.viz.learn_data`
read out what is drawn, shared with the matplotlib report (:mod:`cutpipe.report`).
"""

from __future__ import annotations

import importlib
from typing import Any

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
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_HOMES[name]), name)
