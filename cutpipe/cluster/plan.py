"""The task graph of one or many pipeline files: stages as tasks, deduplicated by artifact.

Each task is one runner call (ingest of a recording, the calibration, the
alignment, fit and simulation of a scenario). Its *plan key* hashes the
stage, the store, the keys of the tasks it reads and the config that stage
sees, so two scenarios — of one pipeline file or of several — that need the
same artifact get one task and wait for it once. The key over-covers the
artifact's own key (every non-stage config table, and the stage's table): it
may keep two tasks whose artifacts turn out equal (the store then computes
it once, under its per-key lock), never merge two that differ.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from cutpipe.core.artifacts import canonical_json
from cutpipe.core.config import Config
from cutpipe.core.errors import ConfigError
from cutpipe.pipeline import Pipeline

__all__ = ["STAGES", "TaskSpec", "build_plan"]

#: The stages in the order of the pipeline (and of the progress view).
STAGES = ("ingest", "calibrate", "align", "fit", "simulate")


@dataclass(frozen=True)
class TaskSpec:
    """One task of the plan (sent to a worker; everything in it pickles).

    Attributes
    ----------
    key : the task's key on the scheduler (``cutpipe-<stage>-<plan key>-<run>``)
    stage : one of :data:`STAGES`
    scenario : the first scenario that needs it (``""`` for the calibration)
    source : what it reads, for messages: a recording path or a scenario name
    store : the store folder, absolute
    config : the config the runner gets (the scenario's for align, fit, simulate)
    deps : keys of the tasks whose results it takes, in order
    """

    key: str
    stage: str
    scenario: str
    source: str
    store: str
    config: Config
    deps: tuple[str, ...]


def _config_part(config: Config, stage: str) -> dict[str, Any]:
    names = [f.name for f in fields(config) if f.name not in ("stages", "source")]
    part = config.params_of(*names)
    part["stage_table"] = dict(config.stages.get(stage, {}))
    return part


def _plan_key(stage: str, store: str, deps: tuple[str, ...], what: Any) -> str:
    blob = canonical_json({"stage": stage, "store": store, "deps": list(deps), "what": what})
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


class _Plan:
    def __init__(self, store: Path, run: str) -> None:
        self.store = str(store)
        self.run = run
        self.tasks: dict[str, TaskSpec] = {}
        self._by_plan_key: dict[str, str] = {}

    def add(
        self, stage: str, scenario: str, source: str, cfg: Config, deps: tuple[str, ...], what: Any
    ) -> str:
        pk = _plan_key(stage, self.store, deps, [what, _config_part(cfg, stage)])
        if pk in self._by_plan_key:
            return self._by_plan_key[pk]
        key = f"cutpipe-{stage}-{pk}-{self.run}"
        self.tasks[key] = TaskSpec(key, stage, scenario, source, self.store, cfg, deps)
        self._by_plan_key[pk] = key
        return key


def build_plan(pipelines: list[Pipeline], store: Path, run: str) -> list[TaskSpec]:
    """Every task of ``pipelines`` into ``store``, each after the tasks it reads.

    Parameters
    ----------
    pipelines : parsed pipeline files
    store : the store folder, absolute
    run : a token unique to this run (part of every task key)
    """
    plan = _Plan(store, run)
    for pipe in pipelines:
        cfg = pipe.base_config()
        ingest: dict[Path, str] = {}
        for _role, scenario, rec in pipe.recordings():
            rec = rec.resolve()
            if rec not in ingest:
                ingest[rec] = plan.add("ingest", scenario, str(rec), cfg, (), str(rec))
        if pipe.scenarios and pipe.calibration is None:
            raise ConfigError(f"{pipe.source}: scenarios need a 'calibration' recording to align")
        if pipe.calibration is None:
            continue
        cal_rec = pipe.calibration.resolve()
        cal = plan.add("calibrate", "", str(cal_rec), cfg, (ingest[cal_rec],), None)
        for sc in pipe.scenarios:
            sc_cfg = pipe.config_for(sc)
            demos = tuple(ingest[d.resolve()] for d in sc.demos)
            aligned = plan.add("align", sc.name, sc.name, sc_cfg, (cal, *demos), None)
            skill = plan.add("fit", sc.name, sc.name, sc_cfg, (aligned,), None)
            plan.add("simulate", sc.name, sc.name, sc_cfg, (skill,), None)
    return list(plan.tasks.values())
