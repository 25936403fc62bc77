"""Robot-side skill loader and DMP rollout: numpy and json only (copy this file to the robot).

    skill = load("out/store/skill-0123abcd")        # the artifact folder
    t, x, q, s, wrench = rollout(skill, tau=10.0, x_goal=[0.5, 0.1, 0.2])
    vic = load_vic("out/store/skill-0123abcd")      # the variable-impedance skill, or None
    v = ds_velocity(vic, "ds1", x_now)              # SEDS; desired_force, arm_damping_of,
                                                    # approach_speed: the IO models
    f_d = desired_force(vic, x_now, in_plane=True)  # as cutpipe's controller reads it

load() verifies the skill's bytes against its manifest before use, as cutpipe does.
Integration as in cutpipe.learn.dmp (docs/method.md §5): semi-implicit Euler
on the learned grid; quaternions (w, x, y, z); wrench interpolated over phase.
"""

import io
import json
from hashlib import sha256
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

A = NDArray[np.float64]

KIND, VERSION = "skill", 2
VERSIONS = (1, 2)  # a v1 skill has no vic.npz


def _mul(a: A, b: A) -> A:  # Hamilton product of (w, x, y, z) quaternions
    w, v, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w * bw - v @ bv], w * bv + bw * v + np.cross(v, bv)])


def _conj(q: A) -> A:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _log(q: A) -> A:  # rotation vector (angle x axis) of a unit quaternion
    q = q if q[0] >= 0 else -q
    n = np.linalg.norm(q[1:])
    return q[1:] * (2.0 * np.arctan2(n, q[0]) / n if n > 1e-12 else 2.0)


def _exp(r: A) -> A:  # unit quaternion of a rotation vector
    a = np.linalg.norm(r)
    k = np.sin(a / 2) / a if a > 1e-12 else 0.5
    return np.concatenate([[np.cos(a / 2)], r * k])


def _verified(folder: Path, content_hash: str | None) -> dict[str, bytes]:
    """The bytes of every data file of a skill folder, checked against its manifest.

    Checks kind and version, that the manifest's ``files`` are plain names of
    the folder (``skill.npz``, and ``vic.npz`` when present) and not links, their
    sha256, and the ``content_hash`` over them (pinned when given).
    """
    m = json.loads((folder / "manifest.json").read_text())
    if m.get("kind") != KIND or m.get("schema_version") not in VERSIONS:
        raise ValueError(
            f"{folder}: not a {KIND} v{VERSION} file: {m.get('kind')} v{m.get('schema_version')}"
        )
    files = m.get("files") or {}
    names = set(files) if isinstance(files, dict) else set()
    if "skill.npz" not in names or not names <= {"skill.npz", "vic.npz"}:
        raise ValueError(f"{folder}: manifest files {sorted(names)} are not a skill's")
    data = {}
    for name in sorted(names):
        f = folder / name
        data[name] = b"" if f.is_symlink() or not f.is_file() else f.read_bytes()
    ins = {n: r.get("content_hash") for n, r in (m.get("inputs") or {}).items()}
    part = dict(files=files, inputs=ins, params=m.get("params", {}), report=m.get("report", {}))
    part = part if m.get("content_hash_covers") else files  # another program's: files alone
    whole = sha256(json.dumps(part, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    if any(sha256(b).hexdigest() != files[n] for n, b in data.items()) or (
        m.get("content_hash") != whole
    ):
        raise ValueError(f"{folder}: skill files do not match their manifest hashes (modified?)")
    if content_hash is not None and content_hash != whole:
        raise ValueError(f"{folder}: content hash {whole} is not the expected {content_hash}")
    return data  # hashed and loaded from the same bytes


def _arrays(data: bytes) -> dict[str, A]:
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def load(folder: str | Path, content_hash: str | None = None) -> dict[str, A]:
    """A skill folder's DMP arrays, verified: kind, version, sha256 of its files, content_hash.

    ``content_hash`` pins the skill (as ``cutpipe inspect`` prints it); refuses any mismatch.
    """
    return _arrays(_verified(Path(folder), content_hash)["skill.npz"])


def rollout(
    a: dict[str, A], tau: Any = None, x_goal: Any = None, q_goal: Any = None, n_steps: Any = None
) -> tuple[A, A, A, A, A]:
    """t (n,) s, x (n, 3) m, q (n, 4) wxyz, s (n,) phase, wrench (n, 6) N and N*m."""
    tau = float(a["tau_s"]) if tau is None else float(tau)
    xg = a["x_goal"] if x_goal is None else np.asarray(x_goal, dtype=float)
    qg = a["q_goal_wxyz"] if q_goal is None else np.asarray(q_goal, dtype=float)
    n = round(float(a["tau_s"]) / float(a["dt_s"])) + 1 if n_steps is None else int(n_steps)
    t = np.linspace(0.0, tau, n)
    s = 1.0 / (1.0 + np.exp(-(np.log(99.0) + float(a["alpha_s"]) * t / tau)))
    phi = np.exp(-a["dmp_widths"][None] * (s[:, None] - a["dmp_centers"][None]) ** 2)
    g = phi / phi.sum(axis=1, keepdims=True)
    fp, fr = g @ a["dmp_weights_pos"], g @ a["dmp_weights_rot"]
    k, d, du = float(a["dmp_stiffness"]), float(a["dmp_damping"]), 1.0 / (n - 1)
    x0, q0 = a["x0"], a["q0_wxyz"]
    x, q = np.empty((n, 3)), np.empty((n, 4))
    x[0], q[0] = x0, q0
    v, eta = np.zeros(3), np.zeros(3)
    for i in range(n - 1):
        e0, eg = _log(_mul(q[i], _conj(q0))), _log(_mul(qg, _conj(q[i])))
        v = v + du * (k * (s[i] * (fp[i] - (x[i] - x0)) + (1 - s[i]) * (xg - x[i])) - d * v)
        eta = eta + du * (k * (s[i] * (fr[i] - e0) + (1 - s[i]) * eg) - d * eta)
        x[i + 1] = x[i] + du * v
        qn = _mul(_exp(eta * du), q[i])
        q[i + 1] = qn / np.linalg.norm(qn)
    order = np.argsort(a["ref_s"])
    xs, fs = a["ref_s"][order], a["ref_wrench"][order]
    wrench = np.column_stack([np.interp(s, xs, fs[:, j]) for j in range(6)])
    return t, x, q, s, wrench


# -- the variable-impedance skill (Wu & Billard; docs/variable-impedance.md) --


def load_vic(folder: str | Path, content_hash: str | None = None) -> dict[str, A] | None:
    """The arrays of a skill's ``vic.npz`` (verified as in :func:`load`), or None without one."""
    data = _verified(Path(folder), content_hash)
    return _arrays(data["vic.npz"]) if "vic.npz" in data else None


def _gauss_weights(priors: A, mu: A, cov: A, u: A) -> A:  # (K, n), normalised over K
    L = np.linalg.cholesky(cov)
    z = (u[None] - mu[:, None]) @ np.transpose(np.linalg.inv(L), (0, 2, 1))
    logw = np.log(priors)[:, None] - 0.5 * np.sum(z**2, axis=2)
    logw -= np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)[:, None]
    w = np.exp(logw - logw.max(axis=0, keepdims=True))
    out: A = w / w.sum(axis=0, keepdims=True)
    return out


def gmr(priors: A, means: A, covs: A, u: A) -> A:
    """GMR mean (n, q) of a GMM over [u, y] at inputs u (n, p)."""
    p = u.shape[1]
    w = _gauss_weights(priors, means[:, :p], covs[:, :p, :p], u)
    gain = covs[:, p:, :p] @ np.linalg.inv(covs[:, :p, :p])
    cond = means[:, None, p:] + (u[None] - means[:, None, :p]) @ np.transpose(gain, (0, 2, 1))
    out: A = np.sum(w[..., None] * cond, axis=0)
    return out


def ds_velocity(vic: dict[str, A], name: str, x: A, attractor: A | None = None) -> A:
    """SEDS velocity (n, 3) m/s of DS ``ds1``/``ds2``/``ds3`` at x (n, 3) m in W."""
    xi = np.atleast_2d(x) - (vic[f"{name}_attractor"] if attractor is None else attractor)
    pri, mu, cov = vic[f"{name}_priors"], vic[f"{name}_means"], vic[f"{name}_covariances"]
    w = _gauss_weights(pri, mu[:, :3], cov[:, :3, :3], xi)
    A_k = cov[:, 3:, :3] @ np.linalg.inv(cov[:, :3, :3])
    out: A = np.sum(w[..., None] * (xi @ np.transpose(A_k, (0, 2, 1))), axis=0)
    return out


def desired_force(vic: dict[str, A], x: A, in_plane: bool = False) -> A:
    """F_d (n, 3) N in W at x (n, 3) m: eq. (7); ``in_plane``: as cutpipe's controller reads it,
    on x's place in the cut's vertical plane, the input across the cut marginalised (§5)."""
    pri, mu, cov = vic["force_gmr_priors"], vic["force_gmr_means"], vic["force_gmr_covariances"]
    u = np.atleast_2d(x)
    if in_plane:
        z, lat = np.array([0.0, 0.0, 1.0]), np.cross(vic["cut_dir"], [0.0, 0.0, 1.0])
        B = np.array([np.cross(z, lat / np.linalg.norm(lat)), z])  # rows: along the cut, up
        T = np.zeros((2 + mu.shape[1] - 3, mu.shape[1]))
        T[:2, :3], T[2:, 3:] = B, np.eye(mu.shape[1] - 3)
        mu, cov, u = mu @ T.T, T @ cov @ T.T, u @ B.T
    return gmr(pri, mu, cov, u)


def approach_speed(vic: dict[str, A], force: A) -> A:
    """v_d (n,) m/s for forces (n, 3) N: eq. (9)."""
    g = "speed_gmr"
    u = np.atleast_2d(force)
    return gmr(vic[f"{g}_priors"], vic[f"{g}_means"], vic[f"{g}_covariances"], u)[:, 0]


def arm_damping_of(vic: dict[str, A], force: A) -> A:
    """GPR mean damping semi-axes (n, 3) N*s/m for forces (n, 3) N: eq. (8)."""
    X, ls, c = vic["gpr_x_train"], vic["gpr_length_scale"], float(vic["gpr_constant"])
    K = c * np.exp(-0.5 * np.sum(((X[:, None] - X[None]) / ls) ** 2, axis=2))
    K[np.diag_indices_from(K)] += float(vic["gpr_noise"]) + 1e-10
    L = np.linalg.cholesky(K)  # as cutpipe.vic.gpr.gpr_mean, step by step (K is ill-conditioned)
    yn = (vic["gpr_y_train"] - vic["gpr_y_mean"]) / vic["gpr_y_std"]
    alpha = np.linalg.solve(L.T, np.linalg.solve(L, yn))
    Ks = c * np.exp(-0.5 * np.sum(((np.atleast_2d(force)[:, None] - X[None]) / ls) ** 2, axis=2))
    out: A = Ks @ alpha * vic["gpr_y_std"] + vic["gpr_y_mean"]
    return out
