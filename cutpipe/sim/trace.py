"""One run's record, shared by every controller (:mod:`cutpipe.sim.registry`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactStep, Energy

__all__ = ["RunTrace", "make_trace"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class RunTrace:
    """One run: n recorded steps (fewer than planned after a protective stop).

    Attributes
    ----------
    t : (n,) s; p_d : (n, 3) m, the commanded flange position; wrench_ff : (n, 6) in E
    q_m : (n, 6) rad; p_m : (n, 3) m; quat_m : (n, 4) wxyz; pos_err_m, rot_err_rad : (n,)
        measured against the commanded pose
    wrench : (n, 6) the sensor (F_fb in E); force_world : (n, 3); plate_fn, length_m : (n,)
    f_fracture, f_friction, f_board : (n, 3) N in W, the decomposition of force_world
    slice_ratio : (n,) mean |ξ| of the advancing edge elements
    limit_hit : (n,) bool; ik_err_m : (n,) |X_r − X_d|
    rho : (n,) the explicit update's stability index against the step's contact (0 if none)
    phase : (n,) int8, 0 for a reference-following controller; press-push-slice
        1 press, 2 push, 3 slice, 4 lift
    energy : Energy, the contact's energies at the end
    stop : "" or the reason of a protective stop
    """

    t: Array
    p_d: Array
    wrench_ff: Array
    q_m: Array
    p_m: Array
    quat_m: Array
    pos_err_m: Array
    rot_err_rad: Array
    ik_err_m: Array
    wrench: Array
    force_world: Array
    plate_fn: Array
    length_m: Array
    f_fracture: Array
    f_friction: Array
    f_board: Array
    slice_ratio: Array
    limit_hit: NDArray[np.bool_]
    rho: Array
    phase: NDArray[np.int8]
    energy: Energy
    stop: str


def make_trace(
    t: Array,
    poses: list[pin.SE3],
    q: list[Array],
    X: list[pin.SE3],
    ik: list[float],
    c: list[ContactStep],
    hit: list[bool],
    rho: list[float],
    stop: str,
    wrench_ff: Array,
    phase: list[int] | None,
    energy: Energy,
) -> RunTrace:
    """The trace of n recorded steps against the commanded poses ``poses[:n]``."""
    n = len(X)
    err = [Xk.actInv(poses[k]) for k, Xk in enumerate(X)]
    quat_xyzw = np.array([pin.Quaternion(Xk.rotation).coeffs() for Xk in X])
    return RunTrace(
        t=np.asarray(t[:n], dtype=np.float64),
        p_d=np.array([P.translation for P in poses[:n]]),
        wrench_ff=np.asarray(wrench_ff[:n], dtype=np.float64),
        q_m=np.array(q),
        p_m=np.array([Xk.translation for Xk in X]),
        quat_m=quat_xyzw[:, [3, 0, 1, 2]],
        pos_err_m=np.array([np.linalg.norm(ek.translation) for ek in err]),
        rot_err_rad=np.array([np.linalg.norm(pin.log3(ek.rotation)) for ek in err]),
        ik_err_m=np.array(ik),
        wrench=np.array([ck.wrench_flange for ck in c]),
        force_world=np.array([ck.force_world for ck in c]),
        plate_fn=np.array([ck.plate_fn for ck in c]),
        length_m=np.array([ck.length_m for ck in c]),
        f_fracture=np.array([ck.f_fracture for ck in c]),
        f_friction=np.array([ck.f_friction for ck in c]),
        f_board=np.array([ck.f_board for ck in c]),
        slice_ratio=np.array([ck.slice_ratio for ck in c]),
        limit_hit=np.array(hit, dtype=bool),
        rho=np.array(rho),
        phase=np.array(phase if phase is not None else [0] * n, dtype=np.int8),
        energy=energy,
        stop=stop,
    )
