"""``cutpipe rollout``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from cutpipe.core.errors import CutpipeError
from cutpipe.core.outdir import check_replaceable_file, record_output
from cutpipe.core.tmpfiles import sweep_own_temporaries, temp_path

#: How far a --goal may lie outside the demonstrated workspace before rollout warns, m.
GOAL_MARGIN_M = 0.05

COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")
#: What the ledger beside an output calls a table rollout wrote (cutpipe.core.outdir).
WHAT = "rollout Parquet table"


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
    strict: Annotated[
        bool,
        typer.Option(
            "--strict",
            help=f"Refuse a --goal more than {GOAL_MARGIN_M} m outside the demonstrated workspace "
            "(default: warn).",
        ),
    ] = False,
) -> None:
    """Roll a skill's DMP out into a Parquet table of pose and feed-forward wrench.

    Columns: t s; x y z m in W; qw qx qy qz; fx fy fz N, tx ty tz N*m in E.
    A goal far from what the demos covered (the box of the skill's reference
    positions, grown by 5 cm) is extrapolation: rollout warns, --strict refuses.

    Example:

    \b
        cutpipe rollout out/store/skill-* --tau 8 --goal 0.57 -0.04 0.30 --out out/rollout.parquet
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    from cutpipe.core.artifacts import open_artifact
    from cutpipe.learn.skill import load_skill

    check_replaceable_file(out, WHAT)
    sweep_own_temporaries(out)
    if tau is not None and not tau > 0:
        raise CutpipeError(f"--tau: expected a positive duration in s, got {tau}")
    if goal is not None and not all(np.isfinite(goal)):
        raise CutpipeError(f"--goal: expected three finite coordinates in m, got {goal}")
    sk = load_skill(open_artifact(skill, "skill"))
    if goal is not None and (gap := sk.goal_outside_m(np.array(goal), GOAL_MARGIN_M)) > 0:
        lo, hi = sk.ref_x.min(axis=0), sk.ref_x.max(axis=0)  # type: ignore[union-attr]
        box = ", ".join(f"{a} {lo[i]:.3f}..{hi[i]:.3f}" for i, a in enumerate("xyz"))
        msg = (
            f"--goal {' '.join(f'{g:g}' for g in goal)} lies {gap:.3f} m beyond the demonstrated "
            f"workspace ({box} m) + {GOAL_MARGIN_M} m"
        )
        if strict:
            raise CutpipeError(msg + "; choose a goal inside it")
        typer.echo(f"warning: {msg}; the rollout extrapolates", err=True)
    r = sk.rollout(tau=tau, x_goal=None if goal is None else np.array(goal, dtype=np.float64))
    data = np.column_stack([r.t, r.x_world, r.quat_wxyz, r.wrench])
    table = pa.table({c: data[:, j] for j, c in enumerate(COLUMNS)})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(out)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, out)
        record_output(out, WHAT)
    finally:
        tmp.unlink(missing_ok=True)
    typer.echo(str(out))
