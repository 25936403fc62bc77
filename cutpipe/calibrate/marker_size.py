"""The marker's side from the robot's metric motion.

The projection of the marker corners is invariant to scaling everything in a
camera's frame, so the side s trades against the translations of the chain
``T_camK_world · T_world_flange · T_flange_marker``: ``T_camK_world`` and
``T_flange_marker`` are free, but the robot's ``T_world_flange`` is metric. The
side is observable when the flange translations cannot be absorbed by the
free transforms — not for rotations about one point fixed in the world and in
the flange (a remote centre of motion), whatever their spread.

The joint reprojection refinement (:mod:`cutpipe.calibrate.refine`) is run
again with one more unknown, ``log(s / size_m)``, from the configured side's
solution. Its standard error is first order, ``σ / ‖(I − P) j_s‖`` with ``j_s``
the Jacobian column of the scale, ``P`` the projection onto the span of the
other columns and ``σ²`` the residual variance; the observability reported is
``‖(I − P) j_s‖ / ‖j_s‖``, the sine of the angle between the scale's column
and the others' span (0: unobservable, 1: independent of every transform).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from cutpipe.calibrate.refine import CameraDetections, perturb, project_corners
from cutpipe.core.frames import invert_transform

__all__ = [
    "MAX_RELATIVE_SE",
    "WARN_RELATIVE",
    "MarkerSizeEstimate",
    "describe",
    "estimate_marker_size",
    "size_warning",
]

Array = NDArray[np.float64]

#: The side is observable when its standard error is at most this share of it.
MAX_RELATIVE_SE = 0.02
#: calibrate warns when the estimate differs from ``[marker] size_m`` by more than this
#: share of it and by more than 3 standard errors.
WARN_RELATIVE = 0.01


@dataclass(frozen=True)
class MarkerSizeEstimate:
    """The marker side the robot's motion gives.

    Attributes
    ----------
    size_m : float, m
        The configured side (``[marker] size_m``).
    est_m : float, m
        The side with the transforms, by the joint refinement.
    se_m : float, m
        Its first-order standard error (``inf`` when exactly unobservable).
    observability : float
        Sine of the angle between the scale's Jacobian column and the span of the
        transforms' columns, in [0, 1].
    observable : bool
        ``se_m <= MAX_RELATIVE_SE * est_m``.
    T_world_cam : dict camera -> array, shape (4, 4)
        The cameras' poses at the estimated side.
    T_marker_flange : array, shape (4, 4)
        ... and the marker mount.
    """

    size_m: float
    est_m: float
    se_m: float
    observability: float
    observable: bool
    T_world_cam: dict[str, Array]
    T_marker_flange: Array

    def as_dict(self) -> dict[str, float | bool]:
        """The figures, as plain JSON data (for the report)."""
        return {
            "size_m": self.size_m,
            "est_m": self.est_m,
            "se_m": self.se_m if np.isfinite(self.se_m) else None,  # type: ignore[dict-item]
            "observability": self.observability,
            "observable": self.observable,
        }


def estimate_marker_size(
    T_world_flange: Array,
    detections: Mapping[str, CameraDetections],
    T_world_cam: Mapping[str, Array],
    T_marker_flange: Array,
    size_m: float,
    robust_scale_px: float = 1.0,
) -> MarkerSizeEstimate:
    """Refine the transforms and the marker side together.

    Parameters
    ----------
    T_world_flange : array, shape (n_windows, 4, 4)
        Mean flange pose of each static window.
    detections : dict camera -> CameraDetections
    T_world_cam : dict camera -> array, shape (4, 4)
        The solution at the configured side (the start).
    T_marker_flange : array, shape (4, 4)
        Likewise.
    size_m : float, m
        The configured side.
    robust_scale_px : float, px
        ``f_scale`` of the soft-L1 loss.

    Returns
    -------
    MarkerSizeEstimate
    """
    cams = list(detections)
    T_cw0 = {c: invert_transform(T_world_cam[c]) for c in cams}
    T_fm0 = invert_transform(T_marker_flange)

    def unpack(x: Array) -> tuple[Array, dict[str, Array], float]:
        T_cw = {c: perturb(T_cw0[c], x[6 + 6 * i : 12 + 6 * i]) for i, c in enumerate(cams)}
        return perturb(T_fm0, x[:6]), T_cw, size_m * float(np.exp(x[-1]))

    def fun(x: Array) -> Array:
        T_fm, T_cw, side = unpack(x)
        out = []
        for c in cams:
            d = detections[c]
            uv = project_corners(T_cw[c], T_world_flange[d.window], T_fm, d.model, side)
            out.append((uv - d.corners_px).ravel())
        return np.concatenate(out)

    n = 7 + 6 * len(cams)
    sol = least_squares(
        fun,
        np.zeros(n),
        method="trf",
        loss="soft_l1",
        f_scale=robust_scale_px,
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=200,
    )
    T_fm, T_cw, est = unpack(sol.x)
    J = np.asarray(sol.jac, dtype=np.float64)
    j_s, others = J[:, -1], J[:, :-1]
    coef = np.linalg.lstsq(others, j_s, rcond=None)[0]
    perp = float(np.linalg.norm(j_s - others @ coef))
    norm = float(np.linalg.norm(j_s))
    dof = max(J.shape[0] - n, 1)
    sigma = float(np.sqrt(np.sum(np.asarray(sol.fun) ** 2) / dof))
    se = est * sigma / perp if perp > 0 else float("inf")
    return MarkerSizeEstimate(
        size_m=float(size_m),
        est_m=est,
        se_m=float(se),
        observability=perp / norm if norm > 0 else 0.0,
        observable=bool(se <= MAX_RELATIVE_SE * est),
        T_world_cam={c: invert_transform(T_cw[c]) for c in cams},
        T_marker_flange=invert_transform(T_fm),
    )


def size_warning(est: MarkerSizeEstimate) -> str | None:
    """One line when the estimate contradicts ``[marker] size_m``, else None.

    Only an observable estimate that differs by more than :data:`WARN_RELATIVE` of the
    configured side and by more than 3 standard errors warns.
    """
    diff = est.est_m - est.size_m
    if not est.observable or abs(diff) <= max(WARN_RELATIVE * est.size_m, 3 * est.se_m):
        return None
    return (
        f"marker side: the robot's motion gives {est.est_m * 1e3:.2f} +- {est.se_m * 1e3:.2f} mm, "
        f"[marker] size_m is {est.size_m * 1e3:.2f} mm ({100 * diff / est.size_m:+.1f} %): "
        f"measure the printed marker and set [marker] size_m = {est.est_m:.5f}"
    )


def describe(est: MarkerSizeEstimate, used_m: float) -> str:
    """One line for the report and the command's output: the estimate, or "not observable"."""
    cfg = f"[marker] size_m {est.size_m * 1e3:.2f} mm"
    used = "the estimate's" if used_m != est.size_m else "the configured side's"
    if not est.observable:
        se = f"{est.se_m * 1e3:.3g} mm" if np.isfinite(est.se_m) else "infinite"
        return (
            f"not observable from these poses (standard error {se}, observability "
            f"{est.observability:.2g}: the flange's translations carry no scale); {cfg} used"
        )
    return (
        f"{est.est_m * 1e3:.2f} +- {est.se_m * 1e3:.2f} mm from the robot's motion "
        f"(observability {est.observability:.2f}; {cfg}); transforms are {used}"
    )
