"""cutpipe: from sensorised-knife cutting demonstrations to robot skill files."""

from __future__ import annotations

from functools import cache

__all__ = ["__version__"]


@cache
def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cutpipe")
    except PackageNotFoundError:  # running from a source tree without install
        return "0.0.0+unknown"


def __getattr__(name: str) -> str:
    # The installed version, looked up on first use: the lookup scans every
    # installed distribution (0.1-0.2 s), which `cutpipe --help` need not pay.
    if name == "__version__":
        return _version()
    raise AttributeError(f"module 'cutpipe' has no attribute {name!r}")
