"""Demos straight from the generator's truth (no rendering), on their own time axes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cutpipe.synth.demos import DemoMotion, DemoParams, demo_motion
from cutpipe.synth.scene import SceneParams, make_scene
from cutpipe.synth.sensors import contact_wrench_flange


@dataclass(frozen=True)
class TruthDemo:
    name: str
    t: np.ndarray  # (n,) s
    x: np.ndarray  # (n, 3) flange position, m, W
    force_world: np.ndarray  # (n, 3) tissue force on the blade, N, W
    wrench_flange: np.ndarray  # (n, 6) at E
    phi: np.ndarray  # (n,) template phase
    motion: DemoMotion


def truth_demos(seed: int = 0, n_demos: int = 4, rate_hz: float = 100.0) -> list[TruthDemo]:
    p = DemoParams()
    scene = make_scene(seed, SceneParams())
    out = []
    for i in range(n_demos):
        mo = demo_motion(scene, p, seed, i)
        t = np.arange(0.0, mo.duration_s, 1.0 / rate_hz)
        x, R = mo.pose(t)
        f = mo.contact_force_world(t)
        w = contact_wrench_flange(scene, R, f)
        out.append(TruthDemo(f"demo_{i:02d}", t, x, f, w, mo.phase(t), mo))
    return out
