"""Pipeline files: which recordings make which scenario, with which config and store.

```toml
config = "cutpipe.toml"                      # relative to this file
store = "../out/store"                       # default store; --out overrides
calibration = "calibration/calibration.mcap"
[[scenario]]
name = "slice"
demos = ["demos/*.mcap"]                     # globs, relative to this file
[scenario.fit]                               # optional: stage tables of this scenario only,
components = 6                               # merged key by key over the config's
```

A scenario's own stage tables (``[scenario.align]``, ``[scenario.fit]``)
override the config file's key by key, so two scenarios can share demos and
differ in one setting.
"""

from __future__ import annotations

import glob
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cutpipe.core.config import Config, config_from_dict
from cutpipe.core.errors import ConfigError, library_reason

__all__ = ["SCENARIO_TABLES", "Pipeline", "Scenario", "load_pipeline"]

#: Stage tables a scenario may override.
SCENARIO_TABLES = ("align", "fit")


@dataclass(frozen=True)
class Scenario:
    """One scenario: its name, its demo recordings and its own stage tables."""

    name: str
    demos: tuple[Path, ...]
    overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class Pipeline:
    """A parsed pipeline file (every path resolved against the file's folder)."""

    source: Path
    config: Path | None
    store: Path
    calibration: Path | None
    scenarios: tuple[Scenario, ...]
    config_doc: Mapping[str, Any] = field(default_factory=dict)

    def recordings(self) -> Iterator[tuple[str, str, Path]]:
        """(role, scenario, path) of every recording, calibration first."""
        if self.calibration is not None:
            yield "calibration", "", self.calibration
        for sc in self.scenarios:
            for demo in sc.demos:
                yield "demo", sc.name, demo

    def base_config(self) -> Config:
        """The config of the pipeline (the file's, without scenario overrides)."""
        return config_from_dict(self.config_doc, str(self.config or self.source))

    def config_for(self, scenario: Scenario) -> Config:
        """The config of one scenario: the file's, its stage tables overridden key by key."""
        doc = {k: dict(v) if isinstance(v, Mapping) else v for k, v in self.config_doc.items()}
        for table, values in scenario.overrides.items():
            doc[table] = _merge(dict(doc.get(table, {})), values)
        return config_from_dict(doc, f"{self.config or self.source} + scenario {scenario.name}")

    def inputs(self) -> list[Path]:
        """Every file the pipeline reads (for make's dependency files)."""
        files = [self.source, *([self.config] if self.config else [])]
        for _role, _sc, rec in self.recordings():
            files.extend(
                sorted(p for p in rec.rglob("*") if p.is_file()) if rec.is_dir() else [rec]
            )
        return list(dict.fromkeys(files))


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), Mapping):
            base[k] = _merge(dict(base[k]), v)
        else:
            base[k] = v
    return base


def _expand(base: Path, pattern: str, where: str) -> list[Path]:
    if any(ch in pattern for ch in "*?["):
        # Path.glob refuses absolute patterns; glob.glob takes both (relative to base).
        root = Path(glob.escape(str(base)))
        full = pattern if Path(pattern).is_absolute() else str(root / pattern)
        found = sorted(Path(p) for p in glob.glob(full, recursive=True))
        if not found:
            raise ConfigError(f"{where}: {pattern!r} matches no recording")
        return found
    path = base / pattern
    if not path.exists():
        raise ConfigError(f"{where}: {pattern!r}: no such recording")
    return [path]


def _read_toml(path: Path, what: str) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: {what} not found") from None
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: unreadable {what} ({library_reason(err)})") from err
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a {what}") from None


def _scenario(base: Path, sc: Any, where: str) -> Scenario:
    if not isinstance(sc, dict) or "name" not in sc or "demos" not in sc:
        raise ConfigError(f"{where}: needs 'name' and 'demos'")
    known = {"name", "demos", *SCENARIO_TABLES}
    if unknown := sorted(set(sc) - known):
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; known: {', '.join(sorted(known))}")
    if not isinstance(sc["demos"], list) or not all(isinstance(p, str) for p in sc["demos"]):
        raise ConfigError(f"{where}: 'demos' must be a list of paths or globs")
    overrides = {}
    for table in SCENARIO_TABLES:
        if table in sc:
            if not isinstance(sc[table], dict):
                raise ConfigError(f"{where}: [{table}] must be a table")
            overrides[table] = sc[table]
    demos = [p for pat in sc["demos"] for p in _expand(base, pat, where)]
    return Scenario(str(sc["name"]), tuple(demos), overrides)


def load_pipeline(path: Path) -> Pipeline:
    """Read and check a pipeline file; every path in it is relative to the file.

    The config file and every scenario's merged config are validated here, so a
    bad setting is refused before any stage runs.
    """
    path = Path(path)
    doc = _read_toml(path, "pipeline file")
    known = {"config", "store", "calibration", "scenario"}
    if unknown := sorted(set(doc) - known):
        raise ConfigError(f"{path}: unknown key {unknown[0]!r}; known: {', '.join(sorted(known))}")
    for key in ("config", "store", "calibration"):
        if key in doc and (not isinstance(doc[key], str) or not doc[key]):
            raise ConfigError(f"{path}: {key}: expected a path in quotes, got {doc[key]!r}")
    if not isinstance(doc.get("scenario", []), list):
        raise ConfigError(
            f"{path}: scenario: expected [[scenario]] tables, got {doc['scenario']!r}"
        )
    base = path.parent
    config = base / doc["config"] if "config" in doc else None
    config_doc = _read_toml(config, "config file") if config is not None else {}
    calibration = _expand(base, doc["calibration"], str(path))[0] if "calibration" in doc else None
    scenarios = [
        _scenario(base, sc, f"{path}: [[scenario]] {i + 1}")
        for i, sc in enumerate(doc.get("scenario", []))
    ]
    names = [s.name for s in scenarios]
    if dupes := sorted({n for n in names if names.count(n) > 1}):
        raise ConfigError(f"{path}: scenario name {dupes[0]!r} used twice")
    store = base / doc.get("store", "store")
    pipe = Pipeline(path, config, store, calibration, tuple(scenarios), config_doc)
    from cutpipe.config_check import check_config

    check_config(pipe.base_config())
    for sc in scenarios:
        check_config(pipe.config_for(sc))
    return pipe
