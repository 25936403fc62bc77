"""What the aligned-set and skill views draw (no drawing here; see :mod:`cutpipe.viz.data`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.core.fields import inputs, optional_field
from cutpipe.core.frames import quat_conj, quat_mul, rotvec_from_quat
from cutpipe.learn.demos import DemoSet, demo_set_from_table
from cutpipe.learn.gmr import gmr_predict
from cutpipe.learn.latent import features_from_demos
from cutpipe.learn.skill import load_skill
from cutpipe.viz.data import demo_track, input_artifact

__all__ = [
    "AlignedData",
    "Curves",
    "SkillData",
    "aligned_data",
    "gmm_ellipses",
    "rotvec_about_mean",
    "skill_data",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Curves:
    """Named demos on their own time axes: t[i] (n_i,) s, x[i] (n_i, 3) m, q[i] (n_i, 4),
    wrench[i] (n_i, 6) N and N·m."""

    names: tuple[str, ...]
    t: tuple[Array, ...]
    x: tuple[Array, ...]
    q: tuple[Array, ...]
    wrench: tuple[Array, ...]

    @classmethod
    def of_set(cls, demos: DemoSet) -> Curves:
        n = demos.n_demos
        return cls(
            demos.names,
            tuple(demos.t[i] for i in range(n)),
            tuple(demos.x_world[i] for i in range(n)),
            tuple(demos.quat_wxyz[i] for i in range(n)),
            tuple(demos.wrench_flange[i] for i in range(n)),
        )


@dataclass(frozen=True)
class AlignedData:
    """An aligned set: after DTW (on the reference axis), before (the demos' own axes) if found,
    and the warping paths (name -> (m, 2) int, reference index i, demo index j)."""

    reference: str
    after: Curves
    before: Curves | None
    paths: dict[str, NDArray[np.int64]]


def aligned_data(art: Artifact) -> AlignedData:
    """Before and after DTW; 'before' comes from the demo artifacts the set names as inputs."""
    after = Curves.of_set(demo_set_from_table(art.table("aligned"), str(art.path)))
    before_items = []
    for name in sorted(inputs(art.manifest, art.path)):
        found = input_artifact(art, name, "demo")
        if found is not None:
            before_items.append(demo_track(found))
    before = None
    if before_items:
        before = Curves(
            tuple(d.name for d in before_items),
            tuple(d.t - d.t[0] for d in before_items),
            tuple(d.x for d in before_items),
            tuple(d.quat_wxyz for d in before_items),
            tuple(d.wrench for d in before_items),
        )
    paths: dict[str, NDArray[np.int64]] = {}
    if art.has_table("paths"):
        p = art.table("paths")
        names = np.asarray(p.column("demo").to_pylist(), dtype=object)
        ij = np.column_stack([p.column("i").to_numpy(), p.column("j").to_numpy()]).astype(np.int64)
        for n in sorted(set(names.tolist())):
            paths[str(n)] = ij[names == n]
    reference = optional_field(art.manifest, "report.reference", str, art.path, "")
    return AlignedData(reference, after, before, paths)


def gmm_ellipses(means: Array, covariances: Array, n_std: float = 2.0, n: int = 65) -> Array:
    """Outlines of each component over its first two dimensions (t, z1).

    Returns
    -------
    array, shape (K, n, 2): t in s, z1 in latent units
    """
    ang = np.linspace(0.0, 2.0 * np.pi, n)
    circle = np.stack([np.cos(ang), np.sin(ang)], axis=1)  # (n, 2)
    out = np.empty((len(means), n, 2))
    for k, (mu, cov) in enumerate(zip(means, covariances, strict=True)):
        vals, vecs = np.linalg.eigh(cov[:2, :2])
        out[k] = mu[:2] + n_std * (circle * np.sqrt(np.maximum(vals, 0.0))) @ vecs.T
    return out


@dataclass(frozen=True)
class SkillData:
    """A skill's figures.

    gmm_outlines (K, n, 2) over (t, z1); gmr_t (n,) s and gmr_z (n, d): the GMR curve;
    ref_t, ref_x (n, 3), ref_q (n, 4), ref_wrench (n, 6): the reference;
    roll_t, roll_x, roll_q, roll_wrench: the DMP rollout; demos (the aligned set, if found)
    and demo_z (L, M, d): their latent coordinates; ref_r, roll_r, demo_r: the orientations
    as rotation vectors from the mean orientation, rad.
    """

    gmm_outlines: Array
    gmm_means: Array
    gmr_t: Array
    gmr_z: Array
    ref_t: Array
    ref_x: Array
    ref_q: Array
    ref_wrench: Array
    roll_t: Array
    roll_x: Array
    roll_q: Array
    roll_wrench: Array
    demos: Curves | None
    demo_z: Array | None
    ref_r: Array
    roll_r: Array
    demo_r: tuple[Array, ...]


def rotvec_about_mean(quat_wxyz: Array, q_mean: Array) -> Array:
    """Orientations as rotation vectors (rad) from the scenario's mean orientation (no wrap)."""
    r: Array = rotvec_from_quat(quat_mul(quat_wxyz, quat_conj(q_mean)))
    return r


def _latent(a: dict[str, Array], demos: DemoSet) -> Array:
    h = features_from_demos(
        demos.x_world, demos.quat_wxyz, demos.wrench_flange, a["quat_mean_wxyz"]
    )
    z: Array = ((h - a["feature_mean"]) / a["feature_scale"] - a["pca_mean"]) @ a[
        "pca_components"
    ].T
    return z


def skill_data(art: Artifact) -> SkillData:
    """The GMM over (t, z), the GMR curve, the reference, the rollout and the demos."""
    a = art.arrays("skill")
    ref_t = a["ref_t"]
    gmr_z = gmr_predict(a["gmm_weights"], a["gmm_means"], a["gmm_covariances"], ref_t)
    roll = load_skill(art).rollout()
    qm = a["quat_mean_wxyz"]
    demos = z = None
    aligned = input_artifact(art, "aligned_set", "aligned_set")
    if aligned is not None:
        ds = demo_set_from_table(aligned.table("aligned"), str(aligned.path))
        demos, z = Curves.of_set(ds), _latent(a, ds)
    return SkillData(
        gmm_outlines=gmm_ellipses(a["gmm_means"], a["gmm_covariances"]),
        gmm_means=a["gmm_means"],
        gmr_t=ref_t,
        gmr_z=gmr_z,
        ref_t=ref_t,
        ref_x=a["ref_x"],
        ref_q=a["ref_quat_wxyz"],
        ref_wrench=a["ref_wrench"],
        roll_t=roll.t,
        roll_x=roll.x_world,
        roll_q=roll.quat_wxyz,
        roll_wrench=roll.wrench,
        demos=demos,
        demo_z=z,
        ref_r=rotvec_about_mean(a["ref_quat_wxyz"], qm),
        roll_r=rotvec_about_mean(roll.quat_wxyz, qm),
        demo_r=tuple(rotvec_about_mean(q, qm) for q in demos.q) if demos is not None else (),
    )
