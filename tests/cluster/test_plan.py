"""The task plan: one task per artifact across pipeline files, each after what it reads."""

from __future__ import annotations

from pathlib import Path

from cutpipe.cluster.plan import build_plan
from cutpipe.pipeline import load_pipeline


def test_scenarios_of_several_files_share_ingest_calibration_and_alignment(
    small_pipeline: Path, tmp_path: Path
) -> None:
    text = small_pipeline.read_text()
    same_fit = small_pipeline.with_name("again.toml")
    same_fit.write_text(text.replace('"small"', '"again"'))
    other_fit = small_pipeline.with_name("k3plan.toml")
    other_fit.write_text(text.replace('"small"', '"k3"') + "[scenario.fit]\ncomponents = 3\n")
    pipes = [load_pipeline(p) for p in (small_pipeline, same_fit, other_fit)]
    plan = build_plan(pipes, tmp_path, "run1")
    stages = [t.stage for t in plan]
    # 4 recordings, 1 calibration, 1 alignment; fits differ only for components = 3
    assert stages.count("ingest") == 4 and stages.count("calibrate") == 1
    assert stages.count("align") == 1
    assert stages.count("fit") == 2 and stages.count("simulate") == 2
    keys = [t.key for t in plan]
    assert len(set(keys)) == len(keys) and all(k.endswith("-run1") for k in keys)
    seen: set[str] = set()
    for t in plan:  # every task comes after the tasks it reads
        assert set(t.deps) <= seen
        seen.add(t.key)
    cal = next(t for t in plan if t.stage == "calibrate")
    align = next(t for t in plan if t.stage == "align")
    assert align.deps[0] == cal.key and len(align.deps) == 1 + 3
