"""One progress view of a cluster run: tasks done / total per stage, and frames detected."""

from __future__ import annotations

import threading
from collections import Counter
from typing import Any

from cutpipe.cluster.plan import STAGES, TaskSpec

__all__ = ["ProgressView"]


class ProgressView:
    """A rich progress display on stderr (nothing when ``quiet``).

    One bar per stage of the plan (tasks done / total, failures named in its
    label) and one of the frames detected, fed by the workers' events.
    """

    def __init__(self, plan: list[TaskSpec], quiet: bool = False) -> None:
        self.quiet = quiet
        self.totals = Counter(s.stage for s in plan)
        self.failed: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._bar: Any = None
        self._rows: dict[str, Any] = {}
        self._frames: Any = None
        self._frame_total = 0
        self._started: set[str] = set()

    def __enter__(self) -> ProgressView:
        if self.quiet:
            return self
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        self._bar = Progress(
            TextColumn("{task.description:24}"),
            BarColumn(),
            MofNCompleteColumn(),
            console=Console(stderr=True),
        )
        self._bar.__enter__()
        self._frames = self._bar.add_task("detect (frames)", total=None)
        for stage in STAGES:
            if self.totals[stage]:
                self._rows[stage] = self._bar.add_task(stage, total=self.totals[stage])
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.__exit__(None, None, None)

    def done(self, spec: TaskSpec, ok: bool) -> None:
        """A task finished (ok) or failed."""
        if self._bar is None:
            return
        with self._lock:
            row = self._rows[spec.stage]
            if not ok:
                self.failed[spec.stage] += 1
                label = f"{spec.stage} ({self.failed[spec.stage]} failed)"
                self._bar.update(row, description=label)
            self._bar.advance(row, 1)

    def event(self, msg: Any) -> None:
        """A worker's progress event: ``{key, label, total}`` or ``{key, advance}``."""
        if self._bar is None or not isinstance(msg, dict):
            return
        with self._lock:
            if msg.get("label") == "detecting markers" and msg["key"] not in self._started:
                self._started.add(msg["key"])
                self._frame_total += int(msg["total"])
                self._bar.update(self._frames, total=self._frame_total)
            elif "advance" in msg and msg["key"] in self._started:
                self._bar.advance(self._frames, int(msg["advance"]))
