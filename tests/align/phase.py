"""Demo tables straight from the generator's truth, and the phase spread of a DTW alignment.

The tables are what the align stage would give with a perfect fusion: the
true flange pose and compensated wrench on a 50 Hz grid, plus white noise
of the size the fused tables carry, trimmed by the stage's own rule. The
true template phase of every sample comes with them, so an alignment can be
scored against the truth without rendering a frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cutpipe.align import AlignParams
from cutpipe.align.trim import active_span
from cutpipe.core.frames import continuous_quat_signs, quat_from_matrix
from cutpipe.synth.demos import PHASE_KNOTS, DemoParams, demo_motion
from cutpipe.synth.motion import min_jerk
from cutpipe.synth.scene import SceneParams, make_scene
from cutpipe.synth.sensors import contact_wrench_flange

Array = NDArray[np.float64]

#: Noise of a fused demo table (position m, quaternion component, force N, torque N·m).
NOISE = (2e-4, 5e-4, 0.05, 0.002)


def truth_tables(
    seed: int, n_demos: int, params: DemoParams | None = None, noise: Sequence[float] = NOISE
) -> tuple[list[dict[str, Array]], list[Array]]:
    """Demo-table columns (``t``, pose, wrench) of ``n_demos`` demos and their true phases.

    Returns
    -------
    series : list of dict of column -> array (n_k,)
    phases : list of array (n_k,)
        The template phase φ ∈ [0, 1] of each sample (0 before the motion, 1 after).
    """
    p = params or DemoParams()
    ap = AlignParams()
    scene = make_scene(seed, SceneParams(scale=p.scale))
    rng = np.random.default_rng([seed, 99])
    series, phases = [], []
    for i in range(n_demos):
        mo = demo_motion(scene, p, seed, i)
        t = np.arange(0.0, mo.duration_s, 1.0 / ap.rate_hz)
        x, R = mo.pose(t)
        q = continuous_quat_signs(quat_from_matrix(R))
        w = contact_wrench_flange(scene, R, mo.contact_force_world(t))
        speed = np.linalg.norm(np.gradient(x, t, axis=0), axis=1)
        a, b = active_span(
            speed, np.linalg.norm(w[:, :3], axis=1), ap.rate_hz,
            ap.trim_speed_m_s, ap.trim_force_n, ap.trim_margin_s,
        )  # fmt: skip
        n = b - a
        x = x[a:b] + rng.normal(0.0, noise[0], (n, 3))
        q = q[a:b] + rng.normal(0.0, noise[1], (n, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        w = w[a:b] + np.column_stack(
            [rng.normal(0.0, noise[2], (n, 3)), rng.normal(0.0, noise[3], (n, 3))]
        )
        cols = {"t": t[a:b] - t[a]}
        cols |= {c: x[:, k] for k, c in enumerate("xyz")}
        cols |= {c: q[:, k] for k, c in enumerate(("qw", "qx", "qy", "qz"))}
        cols |= {c: w[:, k] for k, c in enumerate(("fx", "fy", "fz", "tx", "ty", "tz"))}
        series.append(cols)
        phases.append(mo.phase(t[a:b]))
    return series, phases


def cut_progress(phase: Array) -> Array:
    """True progress along the slice (0 at its start, 1 at its end) of template phases.

    The slice is the template's segment from "pressed in" to "sliced"
    (:data:`~cutpipe.synth.demos.PHASE_KNOTS` 2 → 3), along which the blade
    point moves ``slice_length_m`` with a minimum-jerk profile.
    """
    a, b = PHASE_KNOTS[2], PHASE_KNOTS[3]
    out: Array = min_jerk((np.asarray(phase) - a) / (b - a))
    return out


def cut_spread(j_of_i: Sequence[Array], phases: Sequence[Array], reference: int) -> Array:
    """Spread (max − min over demos) of the true cut progress at each aligned index of the slice.

    A fraction of the cut length, at every aligned index where the reference
    demo is cutting (its progress strictly between 1 % and 99 %).
    """
    progress = [cut_progress(ph) for ph in phases]
    return phase_spread(j_of_i, progress, reference)


def phase_spread(
    j_of_i: Sequence[Array], phases: Sequence[Array], reference: int, lo: float = 0.01
) -> Array:
    """Spread (max − min over the demos) of the true phase at each aligned index, over the cut.

    Parameters
    ----------
    j_of_i : list of array (M,)
        Per demo, the fractional index matched to each reference index.
    phases : list of array (n_k,)
        Per demo, the true phase of each of its samples.
    reference : int
        The reference demo; aligned indices whose true phase is within ``lo``
        of 0 or 1 (holding still, not cutting) are left out.

    Returns
    -------
    spread : array, shape (m,), in units of the whole cut (phase 0 → 1)
    """
    at = np.array(
        [np.interp(j, np.arange(len(ph)), ph) for j, ph in zip(j_of_i, phases, strict=True)]
    )
    ref = phases[reference]
    cut = (ref > lo) & (ref < 1.0 - lo)
    out: Array = (at.max(axis=0) - at.min(axis=0))[cut]
    return out
