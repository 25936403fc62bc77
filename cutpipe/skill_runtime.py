"""Robot-side skill loader and DMP rollout: numpy and json only (copy this file to the robot).

    skill = load("out/store/skill-0123abcd")        # the artifact folder, verified
    t, x, q, s, wrench = rollout(skill, tau=10.0, x_goal=[0.5, 0.1, 0.2])
    vic = load_vic("out/store/skill-0123abcd")      # the variable-impedance skill, or None
    v = ds_velocity(vic, "ds1", x_now)  # and desired_force, approach_speed, arm_damping_of

load() checks the skill's bytes against its manifest as cutpipe does; every bad skill (unreadable,
modified, incomplete, oversized, non-finite) raises SkillError. Rollout as cutpipe.learn.dmp
(docs/method.md §5): semi-implicit Euler on the learned grid; quaternions (w, x, y, z).
"""

import io
import json
import zipfile
from hashlib import sha256
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

A = NDArray[np.float64]

KIND, VERSION, VERSIONS = "skill", 2, (1, 2)  # a v1 skill has no vic.npz
MAX_NPZ_BYTES = 256 << 20  # inflated size of a skill's npz, checked before inflating
SHAPES = {"x0": (3,), "x_goal": (3,), "q0_wxyz": (4,), "q_goal_wxyz": (4,), "tau_s": (),
          "dt_s": (), "alpha_s": (), "dmp_stiffness": (), "dmp_damping": (), "dmp_widths": (-1,),
          "dmp_centers": (-1,), "dmp_weights_pos": (-1, 3), "dmp_weights_rot": (-1, 3),
          "ref_s": (-1,), "ref_wrench": (-1, 6)}  # fmt: skip  # what rollout needs; -1: any
_CONJ = np.array([1.0, -1.0, -1.0, -1.0])  # q * _CONJ: the conjugate of a unit quaternion


class SkillError(ValueError):
    """A skill that must not reach the robot; the message is one line naming the file and why."""


def _mul(a: A, b: A) -> A:  # Hamilton product of (w, x, y, z) quaternions
    w, v, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w * bw - v @ bv], w * bv + bw * v + np.cross(v, bv)])


def _log(q: A) -> A:  # rotation vector (angle x axis) of a unit quaternion
    n = np.linalg.norm((q := q if q[0] >= 0 else -q)[1:])  # the short way round
    return q[1:] * (2.0 * np.arctan2(n, q[0]) / n if n > 1e-12 else 2.0)


def _exp(r: A) -> A:  # unit quaternion of a rotation vector
    a = np.linalg.norm(r)
    return np.concatenate([[np.cos(a / 2)], r * (np.sin(a / 2) / a if a > 1e-12 else 0.5)])


def _verified(folder: Path, content_hash: str | None) -> dict[str, bytes]:
    """The bytes of a skill's files: kind, version, plain names, no links, sha256, content_hash."""
    try:
        doc = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError, RecursionError) as err:
        raise SkillError(f"{folder}: no readable manifest.json ({type(err).__name__})") from None
    m: dict[str, Any] = doc if isinstance(doc, dict) else {"kind": f"a JSON {type(doc).__name__}"}
    kind, version, files = str(m.get("kind"))[:40], m.get("schema_version"), m.get("files", {})
    if kind != KIND or type(version) is not int or version not in VERSIONS:
        raise SkillError(f"{folder}: not a {KIND} v{VERSION} file: {kind} v{str(version)[:20]}")
    ok = isinstance(files, dict) and all(isinstance(v, str) for v in files.values())
    if not ok or "skill.npz" not in files or not set(files) <= {"skill.npz", "vic.npz"}:
        raise SkillError(f"{folder}: manifest 'files' is not a skill's (skill.npz, vic.npz)")
    data = {n: b"" if (f := folder / n).is_symlink() or not f.is_file() else f.read_bytes()
            for n in sorted(files)}  # fmt: skip
    raw: dict[str, Any] = m["inputs"] if isinstance(m.get("inputs"), dict) else {}
    ins = {n: r.get("content_hash") if isinstance(r, dict) else r for n, r in raw.items()}
    part = dict(files=files, inputs=ins, params=m.get("params", {}), report=m.get("report", {}))
    whole = sha256(json.dumps(part if m.get("content_hash_covers") else files, sort_keys=True,
                              separators=(",", ":")).encode()).hexdigest()  # fmt: skip
    bad = any(sha256(b).hexdigest() != files[n] for n, b in data.items())
    if bad or m.get("content_hash") != whole or content_hash not in (None, whole):
        pin = f"content hash {whole} is not the expected {content_hash}"
        raise SkillError(f"{folder}: " + (pin if whole == m.get("content_hash") and not bad else
                         "skill files do not match their manifest hashes (modified?)"))  # fmt: skip
    return data  # hashed and loaded from the same bytes


def _arrays(data: bytes, where: str) -> dict[str, A]:
    """An npz's arrays: sizes checked before inflating, no pickles, numeric, every float finite."""
    try:
        size = sum(i.file_size for i in zipfile.ZipFile(io.BytesIO(data)).infolist())
        out = {} if size > MAX_NPZ_BYTES else dict(np.load(io.BytesIO(data), allow_pickle=False))
    except (OSError, ValueError, EOFError, MemoryError, zipfile.BadZipFile) as err:
        raise SkillError(f"{where}: unreadable npz ({type(err).__name__}); refused") from None
    if size > MAX_NPZ_BYTES:
        raise SkillError(f"{where}: inflates to {size} bytes, over {MAX_NPZ_BYTES}; refused")
    for k, v in out.items():
        if v.dtype.kind not in "biuf":
            raise SkillError(f"{where}: array {k!r} is {v.dtype}, not numeric; refused")
        if v.dtype.kind == "f" and not np.isfinite(v).all():
            i = tuple(int(j) for j in np.argwhere(~np.isfinite(v))[0])
            raise SkillError(f"{where}: array {k!r} is {v[i]} at index {list(i)}; refused")
    return out


def load(folder: str | Path, content_hash: str | None = None) -> dict[str, A]:
    """A skill's verified DMP arrays; ``content_hash`` pins it (as cutpipe inspect prints it)."""
    a = _arrays(_verified(Path(folder), content_hash)["skill.npz"], where := f"{folder}/skill.npz")
    for k, s in SHAPES.items():
        got = a[k].shape if k in a else None
        if got is None or len(got) != len(s) or any(w not in (-1, g) for w, g in zip(s, got)):  # noqa: B905
            raise SkillError(f"{where}: array {k!r} has shape {got}, expected {s}; refused")
    if not (a["tau_s"] > 0 and a["dt_s"] > 0 and a["tau_s"] / a["dt_s"] < 1e7):
        raise SkillError(f"{where}: tau_s {a['tau_s']} and dt_s {a['dt_s']} are not a grid")
    return a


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
    x0, q0, x, q = a["x0"], a["q0_wxyz"], np.tile(a["x0"], (n, 1)), np.tile(a["q0_wxyz"], (n, 1))
    v, eta = np.zeros(3), np.zeros(3)
    for i in range(n - 1):
        e0, eg = _log(_mul(q[i], q0 * _CONJ)), _log(_mul(qg, q[i] * _CONJ))
        v = v + du * (k * (s[i] * (fp[i] - (x[i] - x0)) + (1 - s[i]) * (xg - x[i])) - d * v)
        eta = eta + du * (k * (s[i] * (fr[i] - e0) + (1 - s[i]) * eg) - d * eta)
        x[i + 1] = x[i] + du * v
        qn = _mul(_exp(eta * du), q[i])
        q[i + 1] = qn / np.linalg.norm(qn)
    xs, fs = a["ref_s"][order := np.argsort(a["ref_s"])], a["ref_wrench"][order]
    return t, x, q, s, np.column_stack([np.interp(s, xs, fs[:, j]) for j in range(6)])


def load_vic(folder: str | Path, content_hash: str | None = None) -> dict[str, A] | None:
    """``vic.npz``'s arrays, verified as in :func:`load` (docs/variable-impedance.md), or None."""
    data = _verified(Path(folder), content_hash)
    return _arrays(data["vic.npz"], f"{folder}/vic.npz") if "vic.npz" in data else None


def _gauss_weights(priors: A, mu: A, cov: A, u: A) -> A:  # (K, n), normalised over K
    L = np.linalg.cholesky(cov)
    z = (u[None] - mu[:, None]) @ np.transpose(np.linalg.inv(L), (0, 2, 1))
    logw = np.log(priors)[:, None] - 0.5 * np.sum(z**2, axis=2)
    logw -= np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)[:, None]
    w = np.exp(logw - logw.max(axis=0, keepdims=True))
    return np.asarray(w / w.sum(axis=0, keepdims=True), dtype=np.float64)


def gmr(priors: A, means: A, covs: A, u: A) -> A:
    """GMR mean (n, q) of a GMM over [u, y] at inputs u (n, p)."""
    p = (u := np.atleast_2d(u)).shape[1]
    w = _gauss_weights(priors, means[:, :p], covs[:, :p, :p], u)
    gain = covs[:, p:, :p] @ np.linalg.inv(covs[:, :p, :p])
    cond = means[:, None, p:] + (u[None] - means[:, None, :p]) @ np.transpose(gain, (0, 2, 1))
    return np.asarray(np.sum(w[..., None] * cond, axis=0), dtype=np.float64)


def ds_velocity(vic: dict[str, A], name: str, x: A, attractor: A | None = None) -> A:
    """SEDS velocity (n, 3) m/s of DS ``ds1``/``ds2``/``ds3`` at x (n, 3) m in W."""
    xi = np.atleast_2d(x) - (vic[f"{name}_attractor"] if attractor is None else attractor)
    pri, mu, cov = vic[f"{name}_priors"], vic[f"{name}_means"], vic[f"{name}_covariances"]
    w = _gauss_weights(pri, mu[:, :3], cov[:, :3, :3], xi)
    A_k = cov[:, 3:, :3] @ np.linalg.inv(cov[:, :3, :3])
    return np.asarray(np.sum(w[..., None] * (xi @ np.transpose(A_k, (0, 2, 1))), axis=0))


def desired_force(vic: dict[str, A], x: A, in_plane: bool = False) -> A:
    """F_d (n, 3) N in W at x (n, 3) m, eq. (7); ``in_plane``: as cutpipe's controller (§5)."""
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
    p, m, c = (vic[f"speed_gmr_{k}"] for k in ("priors", "means", "covariances"))
    return gmr(p, m, c, force)[:, 0]


def arm_damping_of(vic: dict[str, A], force: A) -> A:
    """GPR mean damping semi-axes (n, 3) N*s/m for forces (n, 3) N: eq. (8)."""
    X, ls, c = vic["gpr_x_train"], vic["gpr_length_scale"], float(vic["gpr_constant"])
    K = c * np.exp(-0.5 * np.sum(((X[:, None] - X[None]) / ls) ** 2, axis=2))
    K[np.diag_indices_from(K)] += float(vic["gpr_noise"]) + 1e-10
    L = np.linalg.cholesky(K)  # as cutpipe.vic.gpr.gpr_mean, step by step (K is ill-conditioned)
    yn = (vic["gpr_y_train"] - vic["gpr_y_mean"]) / vic["gpr_y_std"]
    alpha = np.linalg.solve(L.T, np.linalg.solve(L, yn))
    Ks = c * np.exp(-0.5 * np.sum(((np.atleast_2d(force)[:, None] - X[None]) / ls) ** 2, axis=2))
    return np.asarray(Ks @ alpha * vic["gpr_y_std"] + vic["gpr_y_mean"], dtype=np.float64)
