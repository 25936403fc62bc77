"""The figures of one run: the paper's Table 2 per wrench axis and the cut quality of Wu & Billard.

- Table 2: max, min and mean of each axis of the measured wrench F_fb (E,
  at the flange origin: fx fy fz N, tx ty tz N·m) over the run.
- Cut quality against the reference: the *expected* cut is the set of kerf
  bins the skill's own reference (followed exactly, plate at offset 0) cuts
  through, to within ``through_tol_m`` of the plate. Cut length % = share of
  those bins cut through in the run; cut depth % = the shallowest cut over
  them relative to the block's height (Wu & Billard use the shallowest cut);
  success = cut length 100 % and no protective stop.
- Peak contact force: the largest |F| of the contact (tissue + plate) in W;
  the plate's normal force separately.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactModel
from cutpipe.sim.controller import RunTrace

__all__ = ["AXES", "run_figures"]

AXES = ("fx", "fy", "fz", "tx", "ty", "tz")


def run_figures(
    trace: RunTrace,
    contact: ContactModel,
    expected: NDArray[np.bool_],
    through_tol: float,
) -> dict[str, Any]:
    """Figures of one run as plain JSON numbers (see the module docstring)."""
    out: dict[str, Any] = {}
    for j, a in enumerate(AXES):
        w = trace.wrench[:, j]
        out[f"{a}_max"], out[f"{a}_min"], out[f"{a}_mean"] = (
            float(w.max()),
            float(w.min()),
            float(w.mean()),
        )
    through = contact.through_cut(through_tol)
    n_exp = int(expected.sum())
    height = contact.box.size[2]
    depth = contact.box.z_top - contact.z_cut
    if n_exp:
        length_pct = 100.0 * float(through[expected].sum()) / n_exp
        depth_pct = 100.0 * min(1.0, float(depth[expected].min() + through_tol) / height)
    else:
        length_pct, depth_pct = 0.0, 0.0
    fmag = np.linalg.norm(trace.force_world, axis=1)
    out.update(
        steps=len(trace.q_m),
        status="stopped" if trace.stop else "ok",
        stop_reason=trace.stop,
        cut_length_pct=length_pct,
        cut_depth_pct=depth_pct,
        success=bool(length_pct >= 100.0 - 1e-9 and not trace.stop),
        peak_contact_force_n=float(fmag.max()),
        peak_plate_force_n=float(trace.plate_fn.max()),
        joint_limit_hits=int(trace.limit_hit.sum()),
        pos_err_max_m=float(trace.pos_err_m.max()),
        pos_err_rms_m=float(np.sqrt(np.mean(trace.pos_err_m**2))),
        rot_err_max_rad=float(trace.rot_err_rad.max()),
        ik_err_max_m=float(trace.ik_err_m.max()),
    )
    return out
