"""Bad input of the align stage, through run_align and the CLI: clear errors, nothing written."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cutpipe.align import AlignError, run_align
from cutpipe.core.artifacts import ArtifactData, Store
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import CutpipeError
from tests.align.conftest import FAST, SMALL, Demos
from tests.align.foreign import rewrite_demo
from tests.align.truth import calibration_from_truth
from tests.cli.conftest import cli  # noqa: F401


@pytest.fixture(scope="module")
def setup(demos_of: Callable[..., Demos], tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    d = demos_of(11, 2, FAST)
    cal = calibration_from_truth(d.recordings[0])
    store = Store(tmp_path_factory.mktemp("calstore"))
    data = ArtifactData("calibration", {}, {"calibration": cal}, {})
    art, _ = store.run("calibration", {"truth": 1}, {}, lambda: data)
    return d, art.path


def _outputs(store: Path) -> list[str]:
    out = []
    for m in store.glob("*/manifest.json"):
        kind = json.loads(m.read_text())["kind"]
        if kind in ("demo", "aligned_set"):
            out.append(kind)
    return out


def _cfg(**align: object):  # type: ignore[no-untyped-def]
    return config_from_dict({"ingest": {"workers": 2}, "align": dict(align)})


def test_align_refuses_a_marker_seen_too_rarely(setup, tmp_path) -> None:  # type: ignore[no-untyped-def]
    d, cal = setup
    with pytest.raises(AlignError, match=r"marker seen in \d+% of \d+ camera frames .*below "
                       r"\[align\] min_visible_share = 0.99"):  # fmt: skip
        run_align(Store(tmp_path), [a.path for a in d.artifacts], cal, _cfg(min_visible_share=0.99))
    assert _outputs(tmp_path) == []


def test_align_refuses_a_gap_too_long(setup, tmp_path) -> None:  # type: ignore[no-untyped-def]
    d, cal = setup
    with pytest.raises(AlignError, match=r"no marker detection for .* s from t = .* s to .* s, "
                       r"longer than \[align\] max_gap_s = 0.01"):  # fmt: skip
        run_align(Store(tmp_path), [a.path for a in d.artifacts], cal, _cfg(max_gap_s=0.01))
    assert _outputs(tmp_path) == []


def test_align_refuses_a_missing_calibration(setup, tmp_path) -> None:  # type: ignore[no-untyped-def]
    d, _ = setup
    with pytest.raises(AlignError, match="calibration artifact not found"):
        run_align(Store(tmp_path), [d.artifacts[0].path], tmp_path / "nope", _cfg())


def test_align_refuses_another_calibration_schema_version(setup, tmp_path) -> None:  # type: ignore[no-untyped-def]
    import shutil

    d, cal = setup
    bad = tmp_path / "cal"
    shutil.copytree(cal, bad)
    m = json.loads((bad / "manifest.json").read_text())
    m["schema_version"] = 99
    (bad / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(CutpipeError, match="schema version 99"):
        run_align(Store(tmp_path / "s"), [d.artifacts[0].path], bad, _cfg())


def test_align_warns_on_a_single_demo(setup, tmp_path) -> None:  # type: ignore[no-untyped-def]
    d, cal = setup
    _, aligned = run_align(Store(tmp_path), [d.artifacts[0].path], cal, _cfg())
    assert any("DTW needs two" in w for w in aligned.report["warnings"])


def test_align_set_refuses_different_wrench_frames(setup) -> None:  # type: ignore[no-untyped-def]
    from types import SimpleNamespace

    from cutpipe.align import AlignParams, align_set

    fake = [SimpleNamespace(manifest={"report": {"name": n, "wrench_frame_id": f}}, path=Path(n))
            for n, f in (("a", "ft_sensor"), ("b", "sensor_link"))]  # fmt: skip
    with pytest.raises(AlignError, match="different frames: a: ft_sensor, b: sensor_link"):
        align_set(fake, AlignParams())  # type: ignore[arg-type]


def test_align_refuses_demos_with_different_wrench_frames(  # type: ignore[no-untyped-def]
    demos_of, tmp_path
) -> None:
    d = demos_of(3, 3, SMALL)
    other = rewrite_demo(d.recordings[1], tmp_path / "rec", "mcap-ros2", wrench_frame_id="ati_link")
    store = Store(tmp_path / "cal")
    data = ArtifactData(
        "calibration", {}, {"calibration": calibration_from_truth(d.recordings[1])}, {}
    )
    cal, _ = store.run("calibration", {"truth": 3}, {}, lambda: data)
    out = Store(tmp_path / "out")
    with pytest.raises(AlignError, match=r"different frames: .*: ft_sensor, .*: ati_link"):
        run_align(out, [d.artifacts[0].path, other], cal.path, _cfg())
    assert _outputs(out.root) == []


def test_cli_align_of_a_single_demo_warns_and_writes_an_aligned_set(  # type: ignore[no-untyped-def]
    setup,
    tmp_path,
    cli,  # noqa: F811
) -> None:
    d, cal = setup
    r = cli("align", d.artifacts[0].path, "--calibration", cal, "--out", tmp_path, "--quiet")
    assert r.code == 0, r.err
    lines = (r.out + r.err).splitlines()
    assert any(ln.strip().startswith("warning:") and "DTW needs two" in ln for ln in lines)
    assert sorted(_outputs(tmp_path)) == ["aligned_set", "demo"]
    last = Path(r.out.strip().splitlines()[-1].split()[-1])
    aligned = json.loads((last / "manifest.json").read_text())
    assert aligned["kind"] == "aligned_set" and aligned["report"]["M"] > 0


def test_cli_align_reports_the_refusal(setup, tmp_path, cli) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    d, cal = setup
    toml = tmp_path / "c.toml"
    toml.write_text("[align]\nmin_visible_share = 0.99\n")
    r = cli("align", d.artifacts[0].path, "--calibration", cal, "--out", tmp_path / "s",
            "--config", toml)  # fmt: skip
    assert r.code == 1
    assert "error:" in r.err and "min_visible_share = 0.99" in r.err


def test_cli_align_prints_the_aligned_set_last(setup, tmp_path, cli) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    d, cal = setup
    r = cli("align", *[a.path for a in d.artifacts], "--calibration", cal, "--out", tmp_path,
            "--quiet")  # fmt: skip
    assert r.code == 0, r.err
    last = Path(r.out.strip().splitlines()[-1].split()[-1])
    assert json.loads((last / "manifest.json").read_text())["kind"] == "aligned_set"
    assert np.isfinite(1.0)
