"""Every command has help with an example; bad paths give one line and exit 1."""

import pytest

COMMANDS = [
    "ingest",
    "calibrate",
    "align",
    "fit",
    "rollout",
    "simulate",
    "view",
    "report",
    "inspect",
    "run",
    "synth calibration",
    "synth demos",
    "export lerobot",
]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help_with_an_example(cli, command):
    r = cli(*command.split(), "--help")
    assert r.code == 0
    assert "Example" in r.out and "cutpipe " in r.out


def test_version(cli):
    r = cli("--version")
    assert r.code == 0 and r.out.startswith("cutpipe ")


def one_line_error(r, *needles):
    assert r.code == 1, r
    assert "Traceback" not in r.err
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.err
    for n in needles:
        assert n in lines[0], lines[0]


def test_missing_recording(cli, tmp_path):
    one_line_error(
        cli("ingest", tmp_path / "nope.mcap", "--out", tmp_path / "s"), "nope.mcap", "no such file"
    )
    assert not (tmp_path / "s").exists() or not any((tmp_path / "s").iterdir())


def test_bad_config_names_the_key(cli, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[marker]\nsize = 1\n")
    rec = tmp_path / "r.mcap"
    rec.write_bytes(b"")
    one_line_error(cli("ingest", rec, "--out", tmp_path / "s", "--config", cfg), "[marker] size")


def test_inspect_of_a_folder_that_is_no_artifact(cli, tmp_path):
    one_line_error(cli("inspect", tmp_path), tmp_path.name)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_example_names_files_that_exist(cli, command):
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    text = cli(*command.split(), "--help").out
    example = text[text.index("Example") :]
    for token in re.findall(r"sample_data/[\w./*-]+", example):
        assert list(root.glob(token)), f"{command}: {token} does not exist"
    # the store paths are those `make run` makes (out/store/<kind>-*), never made-up keys
    for token in re.findall(r"\S*store/\w+-\S+", example):
        assert token.startswith("out/store/") and token.endswith("-*"), (command, token)
