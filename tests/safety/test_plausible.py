"""Implausible values of containers without checksums are dropped and counted, never silent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.camera import ImageJob
from cutpipe.core.config import Config
from cutpipe.ingest.images import decode_gray_checked
from cutpipe.ingest.plausible import Limits, implausible
from cutpipe.ingest.stage import ingest_recording
from cutpipe.synth.render import encode_image
from tests.ingest.foreign_writers import wrench, write_foreign
from tests.ingest.test_detect_pool import _gray

RANGES = np.array([2000.0] * 3 + [200.0] * 3)


def cutting_force(n: int = 2000, seed: int = 0) -> np.ndarray:
    """1 kHz: noise, then a contact that rises within 5 ms and stays (a real step)."""
    rng = np.random.default_rng(seed)
    v = 0.05 * rng.normal(size=(n, 6))
    v[n // 2 :, 2] += -15.0
    v[n // 2 : n // 2 + 5, 2] = np.linspace(0, -15, 5)
    return v


def test_a_clean_signal_with_a_real_contact_step_has_nothing_implausible() -> None:
    bad = implausible(cutting_force(), RANGES, Limits())
    assert not any(b.any() for b in bad.values())


@pytest.mark.parametrize(
    ("value", "reason"),
    [(4.4e-316, "subnormal"), (1e7, "beyond_range"), (-3e3, "beyond_range"), (8.0, "spike")],
)
def test_each_kind_of_damaged_value_is_found(value: float, reason: str) -> None:
    v = cutting_force()
    v[700, 1] = value  # one sample of fy
    bad = implausible(v, RANGES, Limits())
    assert np.flatnonzero(bad[reason]).tolist() == [700]
    assert sum(int(b.sum()) for b in bad.values()) == 1


def test_a_quaternion_far_from_unit_norm_is_beyond_range() -> None:
    p = np.zeros((50, 3)) + 0.3
    norm = np.ones(50)
    norm[10] = 1.5
    assert np.flatnonzero(implausible(p, np.full(3, 10.0), Limits(), norm)["beyond_range"]) == [10]


def test_a_bag_with_damaged_forces_ingests_without_them_and_says_so(tmp_path: Path) -> None:
    ms = 1_000_000
    forces = [(0.01 * np.sin(i), -1.0, 2.0) for i in range(300)]
    forces[50] = (4.4e-316, -1.0, 2.0)
    forces[120] = (0.0, -1.0, 5.0e6)
    path = write_foreign(
        tmp_path / "demo.bag",
        "bag1",
        [wrench(i * ms, force=f, torque=(0.1, 0.2, 0.3)) for i, f in enumerate(forces)],
    )
    data = ingest_recording(path, Config())
    w = data.tables["wrench"]
    assert w.num_rows == 298
    assert 50 * ms not in w.column("t_ns").to_pylist()
    assert data.report["wrench"]["dropped"] == {"subnormal": 1, "beyond_range": 1, "spike": 0}
    assert any("2 implausible samples dropped" in x for x in data.report["warnings"])


def test_a_jpeg_libjpeg_reports_damaged_is_corrupt() -> None:
    jpg = encode_image(_gray(), "jpeg", quality=90)
    assert decode_gray_checked(ImageJob("cam1", 0, "jpeg", jpg))[1] is False
    cut = jpg[: len(jpg) * 2 // 3]  # a truncated transfer: refused by OpenCV, or reported
    gray, corrupt = decode_gray_checked(ImageJob("cam1", 0, "jpeg", cut))
    assert gray is None or corrupt
    sos = jpg.find(b"\xff\xda")
    zeroed = bytearray(jpg)
    zeroed[sos + 400 : sos + 430] = bytes(30)
    assert decode_gray_checked(ImageJob("cam1", 0, "jpeg", bytes(zeroed)))[1]


def _bag_with_known_forces(tmp_path: Path) -> tuple[Path, list[float]]:
    ms = 1_000_000
    fz = [3.0 + 0.01 * np.sin(0.3 * i) for i in range(200)]
    msgs = [wrench(i * ms, force=(1.5, -2.25, f), torque=(0.1, 0.2, 0.3)) for i, f in enumerate(fz)]
    return write_foreign(tmp_path / "demo.bag", "bag1", msgs), fz


def _classify(path: Path, clean) -> str:
    from cutpipe.core.errors import CutpipeError

    try:
        got = ingest_recording(path, Config())
    except CutpipeError:
        return "refused"
    a, b = clean.tables["wrench"].to_pandas(), got.tables["wrench"].to_pandas()
    if a.equals(b):
        return "equal"
    dropped = sum(got.report["wrench"]["dropped"].values())
    m = a.merge(b, on="t_ns", suffixes=("", "_g"))
    changed = any((m[c] != m[f"{c}_g"]).any() for c in ("fx", "fy", "fz", "tx", "ty", "tz"))
    return "counted" if dropped and not changed and len(b) + dropped == len(a) else "silent"


@pytest.mark.parametrize("case", ["exponent_flip", "sign_exponent_flip", "zeroed", "truncated"])
def test_a_mutated_bag_never_differs_without_a_count(tmp_path: Path, case: str) -> None:
    path, fz = _bag_with_known_forces(tmp_path)
    clean = ingest_recording(path, Config())
    data = bytearray(path.read_bytes())
    at = data.find(np.float64(fz[80]).tobytes())  # fz of sample 80, little endian
    assert at > 0
    if case == "exponent_flip":
        data[at + 7] ^= 0x20  # 3.0 becomes 3.0 * 2**512
    elif case == "sign_exponent_flip":
        data[at + 7] ^= 0x40  # into the subnormal range
    elif case == "zeroed":
        data[at : at + 8] = bytes(8)  # 3.0 becomes 0.0: a one-sample spike
    else:
        data = data[: len(data) * 2 // 3]
    path.write_bytes(bytes(data))
    assert _classify(path, clean) in ("refused", "equal", "counted")


def test_a_stream_whose_topic_name_was_damaged_is_named_in_the_warnings(tmp_path: Path) -> None:
    from tests.ingest.foreign_writers import pose

    msgs = [wrench(i * 1_000_000, topic="/ft_sensor/wrencj") for i in range(20)]
    msgs += [pose(i * 10_000_000) for i in range(3)]
    data = ingest_recording(write_foreign(tmp_path / "d.bag", "bag1", msgs), Config())
    assert "wrench" not in data.tables
    assert any(
        w.startswith("wrench: configured topic /ft_sensor/wrench is not in the recording")
        and "/ft_sensor/wrencj" in w
        for w in data.report["warnings"]
    ), data.report["warnings"]
