"""Phases in aligned sets: computed for version 1 sets, carried through DTW by align."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from cutpipe.align.params import AlignParams
from cutpipe.align.stage import align_set
from cutpipe.core.artifacts import ArtifactData, Store
from cutpipe.core.frames import matrix_from_quat
from cutpipe.synth.damping import arm_damping
from cutpipe.vic.demos import aligned_damping, phased_demos
from cutpipe.vic.phases import PhaseParams
from tests.learn.synthetic import aligned_arrays, write_aligned
from tests.vic.synthetic import truth_demos


def test_a_version_1_aligned_set_from_another_program_gets_its_phases_computed(tmp_path):
    art = write_aligned(tmp_path, aligned_arrays(0, 3, 200), foreign=True)
    assert art.manifest["schema_version"] == 1
    pd = phased_demos(art, PhaseParams())
    assert pd.source == "computed" and len(pd.phases) == 3
    for ph in pd.phases:
        assert 0 < ph.cut_start < ph.cut_end < ph.n == 200


def test_align_set_carries_each_demos_phases_onto_the_common_axis(tmp_path):
    store = Store(tmp_path)
    demos = []
    for d in truth_demos(0, 2, rate_hz=50.0):
        cols = {"t": d.t, **{c: d.x[:, i] for i, c in enumerate("xyz")}}
        q = np.tile([1.0, 0.0, 0.0, 0.0], (len(d.t), 1))
        cols |= {c: q[:, i] for i, c in enumerate(("qw", "qx", "qy", "qz"))}
        cols |= {
            c: d.wrench_flange[:, i] for i, c in enumerate(("fx", "fy", "fz", "tx", "ty", "tz"))
        }
        n = len(d.t)
        table = pa.table(
            {
                "t_ns": (d.t * 1e9).astype(np.int64),
                **cols,
                "cam1": np.ones(n, bool),
                "cam2": np.ones(n, bool),
                "pos_std_m": np.zeros(n),
                "rot_std_rad": np.zeros(n),
            }
        )
        damping = pa.table({"t": d.t, **{f"d{a}": arm_damping(d.force_world)[:, i]
                                         for i, a in enumerate("xyz")}})  # fmt: skip
        demos.append(
            store.write(
                ArtifactData(
                    "demo",
                    {"demo": table, "arm_damping": damping},
                    {},
                    {"name": d.name, "wrench_frame_id": "S"},
                ),
                key=d.name * 4,
                params={},
                inputs={},
            )
        )
    data = align_set(demos, AlignParams())
    rows = data.tables["phases"].to_pylist()
    assert {(r["demo"], r["phase"]) for r in rows} == {
        (n, p) for n in ("demo_00", "demo_01") for p in (1, 2, 3)
    }
    written = store.write(data, key="a" * 64, params={}, inputs={})
    pd = phased_demos(written, PhaseParams())
    assert pd.source == "table"
    # the cut phases of both demos land on nearly the same samples of the common axis
    starts = [p.cut_start for p in pd.phases]
    assert abs(starts[0] - starts[1]) <= 0.05 * pd.phases[0].n
    # the damping is warped like the forces: the law still holds on the common axis
    damping = aligned_damping(written, pd.demos)
    assert damping is not None
    f_w = np.einsum(
        "lmij,lmj->lmi",
        matrix_from_quat(pd.demos.quat_wxyz.reshape(-1, 4)).reshape(*damping.shape[:2], 3, 3),
        pd.demos.wrench_flange[..., :3],
    )
    np.testing.assert_allclose(damping, arm_damping(f_w), rtol=0.08, atol=0.5)
