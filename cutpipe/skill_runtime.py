"""Robot-side skill loader and DMP rollout: numpy and json only (copy this file to the robot).

    skill = load("out/store/skill-0123abcd")        # the artifact folder
    t, x, q, s, wrench = rollout(skill, tau=10.0, x_goal=[0.5, 0.1, 0.2])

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

KIND, VERSION = "skill", 1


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


def load(folder: str | Path, content_hash: str | None = None) -> dict[str, A]:
    """A skill folder's arrays, verified: kind, version, sha256 of skill.npz and content_hash.

    ``content_hash`` pins the skill (as ``cutpipe inspect`` prints it); refuses any mismatch.
    """
    folder = Path(folder)
    m = json.loads((folder / "manifest.json").read_text())
    if m.get("kind") != KIND or m.get("schema_version") != VERSION:
        raise ValueError(
            f"{folder}: not a {KIND} v{VERSION} file: {m.get('kind')} v{m.get('schema_version')}"
        )
    f, files = folder / "skill.npz", m.get("files") or {}
    data = b"" if f.is_symlink() else f.read_bytes()  # hashed and loaded from the same bytes
    whole = sha256(json.dumps(files, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    if files != {"skill.npz": sha256(data).hexdigest()} or m.get("content_hash") != whole:
        raise ValueError(f"{folder}: skill.npz does not match its manifest hashes (modified?)")
    if content_hash is not None and content_hash != whole:
        raise ValueError(f"{folder}: content hash {whole} is not the expected {content_hash}")
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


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
