"""Pipeline files: which recordings make which scenario, with which config and store.

```toml
config = "cutpipe.toml"                      # relative to this file
store = "../out/store"                       # default store; --out overrides
calibration = "calibration/calibration.mcap"
[[scenario]]
name = "slice"
demos = ["demos/*.mcap"]                     # globs, relative to this file
```
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from cutpipe.core.errors import ConfigError

__all__ = ["Pipeline", "Scenario", "load_pipeline"]


@dataclass(frozen=True)
class Scenario:
    name: str
    demos: tuple[Path, ...]


@dataclass(frozen=True)
class Pipeline:
    source: Path
    config: Path | None
    store: Path
    calibration: Path | None
    scenarios: tuple[Scenario, ...]

    def recordings(self) -> Iterator[tuple[str, str, Path]]:
        """(role, scenario, path) of every recording, calibration first."""
        if self.calibration is not None:
            yield "calibration", "", self.calibration
        for sc in self.scenarios:
            for demo in sc.demos:
                yield "demo", sc.name, demo


def _expand(base: Path, pattern: str, where: str) -> list[Path]:
    if any(ch in pattern for ch in "*?["):
        found = sorted(base.glob(pattern))
        if not found:
            raise ConfigError(f"{where}: {pattern!r} matches no recording")
        return found
    path = base / pattern
    if not path.exists():
        raise ConfigError(f"{where}: {pattern!r}: no such recording")
    return [path]


def load_pipeline(path: Path) -> Pipeline:
    """Read and check a pipeline file; every path in it is relative to the file."""
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: pipeline file not found") from None
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{path}: unreadable pipeline file ({err})") from err
    known = {"config", "store", "calibration", "scenario"}
    if unknown := sorted(set(doc) - known):
        raise ConfigError(f"{path}: unknown key {unknown[0]!r}; known: {', '.join(sorted(known))}")
    base = path.parent
    config = base / doc["config"] if "config" in doc else None
    calibration = _expand(base, doc["calibration"], str(path))[0] if "calibration" in doc else None
    scenarios = []
    for i, sc in enumerate(doc.get("scenario", [])):
        where = f"{path}: [[scenario]] {i + 1}"
        if not isinstance(sc, dict) or "name" not in sc or "demos" not in sc:
            raise ConfigError(f"{where}: needs 'name' and 'demos'")
        demos = [p for pat in sc["demos"] for p in _expand(base, pat, where)]
        scenarios.append(Scenario(str(sc["name"]), tuple(demos)))
    store = base / doc.get("store", "store")
    return Pipeline(path, config, store, calibration, tuple(scenarios))
