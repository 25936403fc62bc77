"""The figures of one run: the paper's Table 2 per wrench axis and the cut quality of Wu & Billard.

- Table 2: max, min and mean of each axis of the measured wrench F_fb (E,
  at the flange origin: fx fy fz N, tx ty tz N·m) over the run.
- Cut quality against the reference: the *expected* cut is the set of kerf
  bins the skill's own reference (followed exactly, plate at offset 0) cuts
  through: where its edge comes within half of ``through_tol_m`` of the plate
  (the ligament under the crack front at most δ_y + tol, :mod:`cutpipe.sim.contact`);
  a run cuts a bin through within the whole ``through_tol_m`` (the other
  half is left to the tracking error).
  Cut length % = share of those bins cut through in the run; cut depth % =
  the shallowest cut over them relative to a through cut (Wu & Billard use
  the shallowest cut); success = cut length 100 % and no protective stop.
- Peak contact force: the largest |F| of the contact (tissue + plate) in W;
  the plate's normal force separately.
- Chatter: sign changes of the step-to-step change of fz (increments above
  :data:`CHATTER_EPS_N`; smaller ones are skipped) per second of contact,
  over the whole contact and over the steps on the plate; a smooth force
  changes sign only at its extremes, a sampled loop ringing at its Nyquist
  rate (25 Hz) gives up to 49 per second. With it, the largest stability
  index of the admittance against the contact (:func:`contact_rho`; < 1: no
  step-to-step ringing, < 2: stable; 0 for the position baseline).
  Sign changes also come from a force that is merely rough (the kerf's bins
  engage one by one); :func:`ringing_fraction` tells the two apart by the
  spectrum: the share of the contact force's power (linear trend removed,
  Welch) above half the Nyquist rate (12.5 Hz at 50 Hz). A loop ringing at
  25 Hz puts most of it there (about 1), white roughness half, a cutting
  force that follows the motion almost none.
- Energy balance: the knife's work on the environment ``W = −Σ ½ (w_k +
  w_{k+1}) · log6(X_k⁻¹ X_{k+1})`` (the sensor's wrench and the flange's body
  twist over each step, trapezoidal) against the fracture energy ``G A`` of
  the new surface, the friction dissipated along the edge and on the board,
  the board's damping and the energy left in the elastic parts at the end;
  the residual in % of W.
- Press-push-slice: the largest deviation of the vertical force from f_d over
  the slice phase after :data:`SETTLE_S`, in % of f_d; separated: the kerf
  through the whole cross-section.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactModel
from cutpipe.sim.names import AXES
from cutpipe.sim.trace import RunTrace

__all__ = [
    "AXES",
    "CHATTER_EPS_N",
    "SETTLE_S",
    "chatter_rate",
    "knife_work",
    "ringing_fraction",
    "run_figures",
]

#: Time after the slice phase starts before its force is judged, s.
SETTLE_S = 0.5


#: Increments of fz up to this (N) do not count as a change of direction.
CHATTER_EPS_N = 0.02


def chatter_rate(f: NDArray[np.float64], on: NDArray[np.bool_], dt: float) -> float:
    """Sign changes of ``Δf`` per second over the steps where ``on`` (see the module docstring)."""
    d = np.diff(f)
    both = on[1:] & on[:-1]
    changes, last = 0, 0.0
    for dk, ok in zip(d, both, strict=True):
        if not ok:
            last = 0.0
        elif abs(dk) > CHATTER_EPS_N:
            sign = 1.0 if dk > 0.0 else -1.0
            changes += int(last != 0.0 and sign != last)
            last = sign
    seconds = float(on.sum()) * dt
    return changes / seconds if seconds > 0.0 else 0.0


def ringing_fraction(f: NDArray[np.float64], on: NDArray[np.bool_], dt: float) -> float:
    """Share of the power of ``f`` above a quarter of the sample rate, over the contact, in [0, 1].

    ``f`` (n,) is sampled every ``dt`` s; the span from the first to the last step where
    ``on`` is taken, its linear trend removed, and its Welch spectrum (segments of up to
    64 samples) summed above ``1 / (4 dt)`` over the sum above 0 Hz. 0 for fewer than 8
    samples or a constant force.
    """
    from scipy.signal import welch

    idx = np.flatnonzero(on)
    if len(idx) < 8:
        return 0.0
    x = np.asarray(f[idx[0] : idx[-1] + 1], dtype=np.float64)
    k = np.arange(len(x), dtype=np.float64)
    x = x - np.polyval(np.polyfit(k, x, 1), k)
    freq, power = welch(x, fs=1.0 / dt, nperseg=min(64, len(x)))
    total = float(power[freq > 0.0].sum())
    return float(power[freq > 0.25 / dt].sum()) / total if total > 1e-24 else 0.0


def knife_work(trace: RunTrace) -> float:
    """The knife's work on the environment over the run, J (see the module docstring)."""
    quat = trace.quat_m
    X = [
        pin.SE3(pin.Quaternion(float(q[0]), float(q[1]), float(q[2]), float(q[3])).matrix(), p)
        for q, p in zip(quat, trace.p_m, strict=True)
    ]
    w = trace.wrench
    total = 0.0
    for k in range(len(X) - 1):
        xi = pin.log6(X[k].actInv(X[k + 1])).vector
        total -= 0.5 * float((w[k] + w[k + 1]) @ xi)
    return total


def _slice_error(trace: RunTrace, f_d: float, dt: float) -> float | None:
    idx = np.flatnonzero(trace.phase == 3)
    if not len(idx):
        return None
    idx = idx[idx >= idx[0] + int(round(SETTLE_S / dt))]
    if not len(idx):
        return None
    return float(100.0 * np.max(np.abs(trace.force_world[idx, 2] - f_d)) / f_d)


def run_figures(
    trace: RunTrace,
    contact: ContactModel,
    expected: NDArray[np.bool_],
    through_tol: float,
    dt: float,
    f_d: float = 15.0,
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
    depth = contact.depth_fraction(through_tol)
    if n_exp:
        length_pct = 100.0 * float(through[expected].sum()) / n_exp
        depth_pct = 100.0 * float(depth[expected].min())
    else:
        length_pct, depth_pct = 0.0, 0.0
    fmag = np.linalg.norm(trace.force_world, axis=1)
    fz = trace.wrench[:, 2]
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
        chatter_per_s=chatter_rate(fz, fmag > 0.0, dt),
        plate_chatter_per_s=chatter_rate(fz, trace.plate_fn > 0.0, dt),
        stability_index_max=float(trace.rho.max()),
        separated=contact.separated(through_tol),
        peak_normal_force_n=float(trace.force_world[:, 2].max()),
        slice_force_err_pct=_slice_error(trace, f_d, dt),
    )
    e = trace.energy
    work = knife_work(trace)
    parts = e.fracture + e.friction + e.board_friction + e.board_damping + e.stored
    out.update(
        knife_work_j=work,
        fracture_energy_j=e.fracture,
        friction_energy_j=e.friction,
        board_energy_j=e.board_friction + e.board_damping,
        stored_energy_j=e.stored,
        energy_residual_pct=100.0 * (work - parts) / work if abs(work) > 1e-12 else 0.0,
    )
    return out
