"""The whole configuration checked before any stage runs: every table, key, type and range.

Each stage parses its own table into its frozen params dataclass (the known
keys are the dataclass's fields, every number is checked finite by
:func:`cutpipe.core.config.check_params`, ranges by the stage's ``BOUNDS``), so
a key added to a stage later is validated here without more code. This module
only runs every stage's parser once, up front: a ``[fit]`` typo is refused
before ingest starts, not after it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cutpipe.align.params import align_params
from cutpipe.calibrate.params import calibrate_params
from cutpipe.core.config import STAGE_TABLES, Config
from cutpipe.core.errors import ConfigError
from cutpipe.learn.params import fit_params
from cutpipe.sim.params import sim_params
from cutpipe.vic.params import vic_params

__all__ = ["PARSERS", "check_config"]

#: The parser of every stage table that has keys in this version.
PARSERS: dict[str, Callable[[Config], Any]] = {
    "calibrate": calibrate_params,
    "align": align_params,
    "fit": fit_params,
    "vic": vic_params,
    "simulate": sim_params,
}


def check_config(config: Config) -> Config:
    """Run every stage's parser on ``config``; return it unchanged when all accept it.

    Raises
    ------
    ConfigError
        The first bad table or key, ``<file>: [table] key: ...``; a key in a
        table that has none in this version (``[view]``, ``[report]``, ``[run]``).
    """
    for parse in PARSERS.values():
        parse(config)
    where = config.source or "config"
    for table in STAGE_TABLES:
        if table not in PARSERS and (keys := sorted(config.stages.get(table, {}))):
            raise ConfigError(
                f"{where}: [{table}] {keys[0]}: unknown key; [{table}] takes no keys in this "
                f"version (tables with keys: {', '.join(PARSERS)})"
            )
    return config
