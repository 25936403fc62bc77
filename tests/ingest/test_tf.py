"""The flange pose from a frame chain on /tf and /tf_static.

The composition on hand-made trees (interpolation, static edges, gaps, refusals), and
the generator's /tf variant against its PoseStamped variant: the same flange poses,
hence the same calibration.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.stage import calibrate
from cutpipe.core.artifacts import Store
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ConfigError, IngestError
from cutpipe.ingest.run import run_ingest
from cutpipe.ingest.tf import MAX_GAP_S, compose_chain, parse_chain
from cutpipe.synth.calibration import CalibrationParams, generate_calibration
from cutpipe.synth.tfchain import TF_CHAIN

S = 1_000_000_000


def _ts(parent: str, child: str, t_ns: int, p: Any, rotvec: Any = (0, 0, 0)) -> Any:
    x, y, z, w = Rotation.from_rotvec(rotvec).as_quat()
    return SimpleNamespace(
        header=SimpleNamespace(
            stamp=SimpleNamespace(sec=t_ns // S, nanosec=t_ns % S), frame_id=parent
        ),
        child_frame_id=child,
        transform=SimpleNamespace(
            translation=SimpleNamespace(x=p[0], y=p[1], z=p[2]),
            rotation=SimpleNamespace(x=x, y=y, z=z, w=w),
        ),
    )


def _msg(*transforms: Any) -> Any:
    return SimpleNamespace(transforms=list(transforms))


STATIC = [_msg(_ts("world", "base", 0, (0, 0, 0)), _ts("l2", "tool", 0, (0, 0, 0.1)))]


def test_the_chain_is_composed_and_interpolated_at_every_stamp_of_its_edges() -> None:
    # base->l1 at 0 and 10 ms; l1->l2 at 5 ms and 15 ms: stamps 5 and 10 ms are in both spans.
    dyn = [
        _msg(_ts("base", "l1", 0, (0, 0, 0), (0, 0, 0))),
        _msg(_ts("l1", "l2", 5_000_000, (1, 0, 0))),
        _msg(_ts("base", "l1", 10_000_000, (0.2, 0, 0), (0, 0, np.pi / 2))),
        _msg(_ts("l1", "l2", 15_000_000, (1, 0, 0))),
    ]
    tf = compose_chain(dyn, STATIC, "tf:base->tool", "cal.mcap")
    assert tf.t_ns.tolist() == [5_000_000, 10_000_000]
    # at 5 ms: base->l1 half way: 0.1 m along x, 45 deg about z; then (1, 0, 0.1) in l1
    c = np.cos(np.pi / 4)
    np.testing.assert_allclose(tf.p[0], [0.1 + c, c, 0.1], atol=1e-12)
    np.testing.assert_allclose(tf.quat_wxyz[0], [np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)])
    np.testing.assert_allclose(tf.p[1], [0.2, 1.0, 0.1], atol=1e-12)
    used = [(e["parent"], e["child"], e["topic"]) for e in tf.report["transforms"]]
    assert used == [("base", "l1", "/tf"), ("l1", "l2", "/tf"), ("l2", "tool", "/tf_static")]


def test_stamps_across_a_gap_of_an_edge_are_left_out_and_counted() -> None:
    gap = int((MAX_GAP_S + 0.1) * S)
    dyn = [_msg(_ts("base", "l1", t, (0, 0, 0))) for t in (0, 10_000_000, gap, gap + 10_000_000)]
    dyn += [_msg(_ts("l1", "l2", t, (0, 0, 0))) for t in range(0, gap + 10_000_001, 50_000_000)]
    tf = compose_chain(dyn, STATIC, "tf:base->tool", "cal.mcap")
    assert tf.report["left_out_gaps"] > 0
    assert np.all((tf.t_ns <= 10_000_000) | (tf.t_ns >= gap))


@pytest.mark.parametrize(
    ("spec", "static", "match"),
    [
        (
            "tf:base->hand",
            STATIC,
            r"no chain of transforms from base to hand; name two connected frames",
        ),
        ("tf:base->tool", [], r"no chain of transforms from base to tool"),
        ("tf:world->base", STATIC, r"has no transform on /tf \(only static"),
        ("tf:base->tool", [*STATIC, _msg(_ts("base", "l2", 0, (0, 0, 0)))], r"two parents"),
    ],
)
def test_a_chain_that_cannot_be_composed_is_refused(spec: str, static: Any, match: str) -> None:
    dyn = [_msg(_ts("base", "l1", t, (0, 0, 0)), _ts("l1", "l2", t, (0, 0, 0))) for t in (0, 1)]
    with pytest.raises(IngestError, match=rf"^/tf in cal\.mcap: .*{match}"):
        compose_chain(dyn, static, spec, "cal.mcap")


def test_the_config_takes_a_frame_chain_for_the_flange_pose_only() -> None:
    assert parse_chain(TF_CHAIN) == ("base_link", "tool0")
    assert config_from_dict({"topics": {"flange_pose": TF_CHAIN}}).topics.flange_pose == TF_CHAIN
    with pytest.raises(ConfigError, match=r"\[topics\] flange_pose.*tf:<base>-><tool>"):
        config_from_dict({"topics": {"flange_pose": "tf:base_link->"}})
    with pytest.raises(ConfigError, match=r"\[topics\] wrench.*start with '/'"):
        config_from_dict({"topics": {"wrench": TF_CHAIN}})


@pytest.fixture(scope="module")
def variants(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """One small rendered session, written with a PoseStamped and with a /tf flange pose."""
    tmp = tmp_path_factory.mktemp("tf")
    store = Store(tmp / "store")
    out = {}
    for name, tf in (("pose", False), ("tf", True)):
        p = CalibrationParams(
            n_poses=6, scale=0.3, camera_rate_hz=4.0, wrench_rate_hz=50.0, flange_pose_tf=tf
        )
        rec = generate_calibration(tmp / name, seed=5, params=p, fmt="bag2")
        cfg = config_from_dict({"topics": {"flange_pose": TF_CHAIN}} if tf else {})
        art, _ = run_ingest(store, rec, cfg)
        out[name] = (art, cfg)
    return out


def test_the_tf_variant_gives_the_flange_poses_and_calibration_of_the_pose_variant(
    variants: dict[str, Any],
) -> None:
    (a, cfg_a), (b, cfg_b) = variants["pose"], variants["tf"]
    fa, fb = a.table("flange_pose"), b.table("flange_pose")
    assert fa.column("t_ns").to_pylist() == fb.column("t_ns").to_pylist()
    for col in ("x", "y", "z", "qw", "qx", "qy", "qz"):
        np.testing.assert_allclose(fb.column(col).to_numpy(), fa.column(col).to_numpy(), atol=1e-12)
    used = b.report["flange_pose"]["tf"]["transforms"]
    assert [(e["child"], e["topic"]) for e in used] == [
        ("link3", "/tf"),
        ("link6", "/tf"),
        ("tool0", "/tf_static"),
    ]
    ca = calibrate(a, cfg_a, CalibrateParams(), only="hand-eye").arrays["calibration"]
    cb = calibrate(b, cfg_b, CalibrateParams(), only="hand-eye").arrays["calibration"]
    assert set(ca) == set(cb) and "T_world_cam1" in ca
    for k in ca:
        np.testing.assert_allclose(cb[k], ca[k], atol=1e-9, err_msg=k)
