"""The progress callbacks a runner passes in; the CLI draws them, tests ignore them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Progress"]


@dataclass
class Progress:
    """Callbacks a runner passes in to show progress; both may be no-ops."""

    start: Callable[[str, int], None] = lambda label, total: None
    advance: Callable[[int], None] = lambda n: None
