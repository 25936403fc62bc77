"""``cutpipe rollout``."""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Annotated

import typer

from cutpipe.core.errors import CutpipeError
from cutpipe.core.outdir import check_replaceable_file

COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


def _is_rollout(path: Path) -> bool:
    """A Parquet file with exactly the rollout's columns: one this command wrote."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return tuple(pq.read_schema(path).names) == COLUMNS
    except pa.ArrowException:
        return False


def rollout(
    skill: Annotated[Path, typer.Argument(help="A `skill` artifact folder.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Parquet file to write.")],
    tau: Annotated[
        float | None, typer.Option("--tau", help="Duration, s (default: learned).")
    ] = None,
    goal: Annotated[
        tuple[float, float, float] | None,
        typer.Option("--goal", help="Goal position X Y Z in the world, m (default: learned)."),
    ] = None,
) -> None:
    """Roll a skill's DMP out into a Parquet table of pose and feed-forward wrench.

    Columns: t s; x y z m in W; qw qx qy qz; fx fy fz N, tx ty tz N*m in E.

    Example:

        cutpipe rollout out/store/skill-0123abcd --tau 10 --goal 0.5 0.1 0.2 --out cut.parquet
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    from cutpipe.core.artifacts import open_artifact
    from cutpipe.learn.skill import load_skill

    if tau is not None and not tau > 0:
        raise CutpipeError(f"--tau: expected a positive duration in s, got {tau}")
    sk = load_skill(open_artifact(skill, "skill"))
    r = sk.rollout(tau=tau, x_goal=None if goal is None else np.array(goal, dtype=np.float64))
    check_replaceable_file(out, _is_rollout, "rollout Parquet table")
    data = np.column_stack([r.t, r.x_world, r.quat_wxyz, r.wrench])
    table = pa.table({c: data[:, j] for j, c in enumerate(COLUMNS)})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    typer.echo(str(out))
