"""cutpipe: from sensorised-knife cutting demonstrations to robot skill files."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("cutpipe")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
