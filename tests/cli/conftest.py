"""Run the cutpipe CLI in-process, the way a user runs it (through ``main``)."""

from __future__ import annotations

import sys
from dataclasses import dataclass

import pytest

from cutpipe.cli.main import main


@dataclass
class Result:
    code: int
    out: str
    err: str


@pytest.fixture
def cli(capsys, monkeypatch):
    monkeypatch.delenv("CUTPIPE_DEBUG", raising=False)

    def run(*args: str) -> Result:
        monkeypatch.setattr(sys, "argv", ["cutpipe", *map(str, args)])
        code = 0
        try:
            main()
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        captured = capsys.readouterr()
        return Result(code, captured.out, captured.err)

    return run
