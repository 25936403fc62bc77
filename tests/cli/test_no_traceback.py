"""No traceback, ever, for user input: one line of at most 200 characters naming what and the fix.

One test per case of issue 12 (and issue 11 item 6), then one test that runs every
command with a corpus of wrong arguments and fails on any traceback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.writer import Writer

from cutpipe.core.errors import library_reason, one_line
from tests.ingest.foreign_writers import SUFFIX, wrench, write_foreign

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_CAL = ROOT / "sample_data" / "calibration" / "calibration_seed7.mcap"
T0 = 1_700_000_000_000_000_000


def one_line_error(r, *needles: str) -> str:  # type: ignore[no-untyped-def]
    assert r.code == 1, r
    assert "Traceback" not in r.err, r.err
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.err
    assert len(lines[0]) <= 200, lines[0]
    for n in needles:
        assert n in lines[0], lines[0]
    return str(lines[0])


def _config(tmp_path: Path, text: str | bytes, name: str = "c.toml") -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("[marker]\nsize_m = inf\n", ["[marker] size_m", "inf"]),
        ("[fit]\nreg_covar = inf\n", ["[fit] reg_covar", "finite", "inf"]),
        ("[fit]\nref_dt_s = 1e-9\n", ["[fit] ref_dt_s", "memory bound", "1e-09"]),
        ("[align]\nrate_hz = nan\n", ["[align] rate_hz", "nan"]),
        ("[simulate]\nkerf_bin_m = 1e-12\n", ["[simulate] kerf_bin_m", "memory bound"]),
        ("[calibrate]\nmax_condition = inf\n", ["[calibrate] max_condition", "inf"]),
        ("fit = 3\n", ["[fit] must be a table", "3"]),
        ("[fit]\nreg_covr = 1\n", ["[fit] reg_covr", "did you mean 'reg_covar'"]),
        ("[view]\nwidth = 3\n", ["[view] width", "unknown key"]),
        ("[run]\njobs = 3\n", ["[run] jobs", "unknown key"]),
        ("[fit.admittance]\nK = [1, 2]\n", ["[fit] admittance.K"]),
    ],
)
def test_a_bad_config_value_is_one_line_before_any_stage_runs(cli, tmp_path, text, needles):  # type: ignore[no-untyped-def]
    cfg = _config(tmp_path, text)
    # the recording does not exist: the config must be refused before it is looked at
    r = cli("ingest", tmp_path / "absent.mcap", "--out", tmp_path / "s", "--config", cfg)
    one_line_error(r, "c.toml", *needles)
    assert not (tmp_path / "s").exists()


def test_a_config_that_is_not_utf8_is_one_line(cli, tmp_path):  # type: ignore[no-untyped-def]
    cfg = _config(tmp_path, b"[marker]\nsize_m = 0.06 # \xe9t\xe9\n")
    one_line_error(
        cli("calibrate", SAMPLE_CAL, "--out", tmp_path / "s", "--config", cfg),
        "c.toml",
        "not UTF-8",
        "0xe9",
        "save the config as UTF-8",
    )


def test_every_stage_command_checks_every_table(cli, tmp_path):  # type: ignore[no-untyped-def]
    cfg = _config(tmp_path, "[simulate]\nmu = -1\n")
    for cmd in ("ingest", "calibrate", "fit", "simulate"):
        one_line_error(
            cli(cmd, tmp_path / "x", "--out", tmp_path / "s", "-c", cfg), "[simulate] mu"
        )
    one_line_error(
        cli("align", tmp_path / "x", "--calibration", tmp_path, "--out", tmp_path / "s", "-c", cfg),
        "[simulate] mu",
    )


def _pipeline(tmp_path: Path, fit: str = "") -> Path:
    demos = (ROOT / "sample_data" / "demos").resolve()
    text = (
        f'config = "{ROOT / "sample_data" / "cutpipe.toml"}"\n'
        f'calibration = "{SAMPLE_CAL}"\n'
        f'[[scenario]]\nname = "abs"\ndemos = ["{demos}/*.mcap"]\n'
    )
    if fit:
        text += f"[scenario.fit]\n{fit}\n"
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


def test_an_absolute_glob_in_a_pipeline_matches(tmp_path):  # type: ignore[no-untyped-def]
    from cutpipe.pipeline import load_pipeline

    pipe = load_pipeline(_pipeline(tmp_path))
    assert [d.name for d in pipe.scenarios[0].demos] == sorted(
        p.name for p in (ROOT / "sample_data" / "demos").glob("*.mcap")
    )


def test_run_refuses_a_fit_typo_before_ingest_starts(cli, tmp_path):  # type: ignore[no-untyped-def]
    r = cli("run", _pipeline(tmp_path, "reg_covr = 1"), "--out", tmp_path / "s")
    one_line_error(r, "scenario abs", "[fit] reg_covr", "reg_covar")
    assert not (tmp_path / "s").exists()  # nothing was ingested


def _artifact(tmp_path: Path, manifest: dict, files: dict[str, bytes] | None = None) -> Path:  # type: ignore[type-arg]
    d = tmp_path / "art"
    d.mkdir()
    (d / "manifest.json").write_text(json.dumps(manifest))
    for name, data in (files or {}).items():
        (d / name).write_bytes(data)
    return d


@pytest.mark.parametrize(
    ("manifest", "needles"),
    [
        ({"kind": "skill", "schema_version": 1, "files": ["skill.npz"]}, ["'files' must be"]),
        ({"kind": "aligned_set", "schema_version": 1, "tables": "aligned"}, ["'tables' must be"]),
        ({"kind": "skill", "schema_version": 1, "inputs": {"a": 3}}, ["'inputs' entry 'a'"]),
        ({"kind": "skill", "schema_version": 1, "report": []}, ["'report' must be"]),
    ],
)
def test_a_manifest_of_the_wrong_shape_is_one_line(cli, tmp_path, manifest, needles):  # type: ignore[no-untyped-def]
    art = _artifact(tmp_path, manifest)
    one_line_error(cli("inspect", art), "manifest.json", *needles)


@pytest.mark.parametrize(
    "command",
    [["inspect"], ["rollout", "--out", "r.parquet"], ["simulate", "--out", "s"]],
)
def test_a_skill_npz_that_is_not_a_zip_is_one_line(cli, tmp_path, command):  # type: ignore[no-untyped-def]
    art = _artifact(tmp_path, {"kind": "skill", "schema_version": 1}, {"skill.npz": b"not a zip"})
    args = [
        command[0],
        art,
        *[tmp_path / a if a.endswith(("parquet", "s")) else a for a in command[1:]],
    ]
    r = cli(*args)
    if command == ["inspect"]:  # inspect shows what there is and says the figures are missing
        assert r.code == 0 and "figures" in r.out, r
        return
    one_line_error(r, "skill.npz", "not an npz", "numpy.savez")


def test_a_broken_ros2_metadata_yaml_is_one_line(cli, tmp_path):  # type: ignore[no-untyped-def]
    bag = write_foreign(tmp_path / f"demo{SUFFIX['bag2-sqlite3']}", "bag2-sqlite3", [wrench(T0)])
    (bag / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 5\n   storage_identifier: [sqlite3\n"
    )
    one_line_error(cli("inspect", bag), "metadata.yaml", "not valid YAML", "line 3")


def test_a_message_definition_that_does_not_parse_is_one_line(cli, tmp_path):  # type: ignore[no-untyped-def]
    path = tmp_path / "bad_schema.mcap"
    definition = "\n".join(["float64 x", "float64 y z w", "string@ q"] * 8)
    with path.open("wb") as fh:
        w = Writer(fh)
        w.start("ros2", "test")
        sid = w.register_schema("geometry_msgs/msg/WrenchStamped", "ros2msg", definition.encode())
        cid = w.register_channel("/ft_sensor/wrench", "cdr", sid)
        for i in range(3):
            w.add_message(cid, T0 + i, b"\x00\x01\x00\x00" + bytes(60), T0 + i)
        w.finish()
    r = cli("ingest", path, "--out", tmp_path / "s", "-q")
    line = one_line_error(r, "/ft_sensor/wrench", "bad_schema.mcap")
    assert "float64 y z w" not in line.split("near")[0]  # the definition is not embedded


def test_a_bytes_repr_is_shortened_and_lines_are_joined() -> None:
    msg = "rec.mcap: cannot deserialize (" + repr(b"\x00\x01" * 300) + ")\n  second line"
    out = one_line(msg)
    assert len(out) <= 200 and "\n" not in out and "(" in out and "chars)" in out
    assert out.startswith("rec.mcap: cannot deserialize")


def test_a_yaml_error_becomes_its_problem_and_line() -> None:
    import yaml

    with pytest.raises(yaml.YAMLError) as info:
        yaml.safe_load("a: 1\n b: [\n")
    assert (
        library_reason(info.value)
        == "YAML: mapping values are not allowed here at line 2, column 3"
    )


def test_libjpeg_warnings_do_not_reach_the_terminal() -> None:
    code = (
        "import cv2, numpy as np\n"
        "from cutpipe.core.camera import ImageJob\n"
        "from cutpipe.ingest.images import decode_gray\n"
        "img = (np.arange(64 * 64) % 251).astype(np.uint8).reshape(64, 64)\n"
        "b = bytearray(cv2.imencode('.jpg', img)[1].tobytes()); b[300:340] = bytes(40)\n"
        "assert decode_gray(ImageJob('cam1', 0, 'jpeg', bytes(b))) is None\n"
        "import sys; print('after', file=sys.stderr)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "after\n"  # libjpeg's "Corrupt JPEG data" is gone, stderr itself works


# ---- the corpus: every command with wrong arguments; any traceback fails the test ----


def _corpus(tmp: Path) -> list[list[str | Path]]:
    nothing = tmp / "nothing"
    empty = tmp / "empty.mcap"
    empty.write_bytes(b"")
    junk = tmp / "junk.bag"
    junk.write_bytes(os.urandom(512))
    folder = tmp / "folder"
    folder.mkdir()
    (folder / "manifest.json").write_text("{not json")
    text = tmp / "text.toml"
    text.write_text("this is = = not toml")
    pipe = tmp / "pipe.toml"
    pipe.write_text('calibration = 3\n[[scenario]]\nname = "a"\ndemos = "x"\n')
    s = tmp / "s"
    return [
        ["ingest", nothing, "--out", s],
        ["ingest", empty, "--out", s],
        ["ingest", junk, "--out", s],
        ["ingest", folder, "--out", s],
        ["ingest", SAMPLE_CAL, "--out", s, "--config", text],
        ["ingest", SAMPLE_CAL, "--out", s, "--config", nothing],
        ["calibrate", nothing, "--out", s],
        ["calibrate", junk, "--out", s],
        ["calibrate", SAMPLE_CAL, "--out", s, "--only", "everything"],
        ["align", nothing, "--calibration", nothing, "--out", s],
        ["align", junk, "--calibration", folder, "--out", s],
        ["fit", nothing, "--out", s],
        ["fit", folder, "--out", s],
        ["fit", nothing, "--out", s, "--latent-dim", "two"],
        ["fit", nothing, "--out", s, "--components", "-3"],
        ["rollout", nothing, "--out", tmp / "r.parquet"],
        ["rollout", folder, "--out", tmp / "r.parquet", "--tau", "-1"],
        ["rollout", nothing, "--out", tmp / "r.parquet", "--tau", "nan"],
        ["rollout", nothing, "--out", tmp / "r.parquet", "--goal", "a", "b", "c"],
        ["simulate", nothing, "--out", s],
        ["simulate", nothing, "--out", s, "--plate-offset", "x:y"],
        ["simulate", nothing, "--out", s, "--plate-offset", "0:1:0"],
        ["simulate", nothing, "--out", s, "--controller", "pid"],
        ["simulate", nothing, "--out", s, "--robot", "r2d2"],
        ["view", nothing, "-o", tmp / "v.rrd"],
        ["view", folder, "-o", tmp / "v.rrd"],
        ["report", nothing, "-o", tmp / "rep"],
        ["report", junk, "-o", tmp / "rep"],
        ["inspect", nothing],
        ["inspect", empty],
        ["inspect", junk],
        ["inspect", folder],
        ["inspect", folder / "manifest.json"],
        ["run", nothing],
        ["run", text],
        ["run", pipe],
        ["synth", "calibration", "--out", tmp / "syn", "--poses", "1"],
        ["synth", "demos", "--out", tmp / "syn", "--format", "avi"],
        ["inspect", "--json", "true"],
        ["frobnicate"],
        ["fit", "--no-such-option"],
    ]


def test_no_command_shows_a_traceback_for_wrong_arguments(cli, tmp_path):  # type: ignore[no-untyped-def]
    for args in _corpus(tmp_path):
        r = cli(*args)  # an exception other than SystemExit fails the test here
        shown = " ".join(map(str, args))
        assert r.code != 0, shown
        assert "Traceback" not in r.err, (shown, r.err)
        if r.code == 1:
            lines = [ln for ln in r.err.splitlines() if ln.strip()]
            assert len(lines) == 1 and len(lines[0]) <= 200, (shown, r.err)
