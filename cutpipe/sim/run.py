"""The runner of the simulate stage: open the skill, simulate, write into the store."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store, hash_path, open_artifact
from cutpipe.core.config import Config
from cutpipe.core.progress import Progress
from cutpipe.robots import urdf_path
from cutpipe.sim.params import SimParams, sim_params
from cutpipe.sim.stage import n_runs, simulate

__all__ = ["SIMULATE_VERSION", "run_simulate", "simulate_stage_params"]

#: Bumped when the stage's output changes for the same inputs and parameters.
SIMULATE_VERSION = 4


def simulate_stage_params(params: SimParams) -> dict[str, Any]:
    """Everything that determines the simulation artifact (hashed into its key)."""
    urdf = hash_path(urdf_path(params.robot))
    return {"simulate": {**params.as_dict(), "urdf_sha256": urdf, "version": SIMULATE_VERSION}}


def run_simulate(
    store: Store,
    skill: Path,
    config: Config,
    robot: str | None = None,
    offsets: str | None = None,
    controller: str | None = None,
    progress: Progress | None = None,
    experiments: str | None = None,
    trials: int | None = None,
) -> tuple[Artifact, bool]:
    """Simulate a ``skill`` artifact folder; options override ``[simulate]``.

    Returns
    -------
    artifact, skipped : skipped is True when an identical simulation was reused
    """
    params = sim_params(config, robot, offsets, controller, experiments, trials)
    art = open_artifact(Path(skill), "skill")
    inputs = {"skill": InputRef(str(skill), art.content_hash)}
    prog = progress or Progress()

    def compute() -> ArtifactData:
        prog.start("simulate", n_runs(params))
        return simulate(art, params, lambda c, o: prog.advance(1))

    return store.run("simulation", simulate_stage_params(params), inputs, compute)
