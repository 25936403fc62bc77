"""cutpipe.viz: rerun views of every artifact kind (``cutpipe view``).

:func:`write_rrd` logs artifacts into one ``.rrd`` file with an explicit
blueprint per kind; :mod:`cutpipe.viz.data` and :mod:`cutpipe.viz.learn_data`
read out what is drawn, shared with the matplotlib report (:mod:`cutpipe.report`).
"""

from cutpipe.viz.view import APPLICATION_ID, VIEWS, ViewResult, entity_root, write_rrd

__all__ = ["APPLICATION_ID", "VIEWS", "ViewResult", "entity_root", "write_rrd"]
