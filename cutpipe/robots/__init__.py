"""The robot models ``cutpipe simulate`` ships: URDF files, chosen by ``--robot NAME``.

Each file cites the source of its parameters in its header comment. Every
model ends in a frame named ``flange`` (the tool flange, frame E of docs/contract.md).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["ROBOTS", "urdf_path"]

#: Robot name -> URDF file in this package.
ROBOTS: dict[str, str] = {"ur5e": "ur5e.urdf"}


def urdf_path(name: str) -> Path:
    """The shipped URDF of robot ``name`` (a key of :data:`ROBOTS`); KeyError otherwise."""
    return Path(str(files(__name__).joinpath(ROBOTS[name])))
