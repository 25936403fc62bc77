"""The project stands alone: every document the code and docs cite is in the repository."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = [
    *ROOT.joinpath("cutpipe").rglob("*.py"),
    *ROOT.joinpath("tests").rglob("*.py"),
    *ROOT.joinpath("bench").rglob("*.py"),
    *ROOT.glob("*.md"),
    *ROOT.joinpath("docs").glob("*.md"),
    *ROOT.joinpath("pipelines").glob("*"),
    *ROOT.joinpath("sample_data").glob("*.md"),
    *ROOT.joinpath("sample_data").glob("*.toml"),
]
OUTSIDE = re.compile(r"\b(DESIGN|METHOD)\.md\b")
DOC_REF = re.compile(r"\bdocs/([\w.-]+\.md)\b")
THIS = Path(__file__).resolve()


def test_no_reference_points_outside_the_repository() -> None:
    hits = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in SOURCES
        if p.is_file() and p.resolve() != THIS
        for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert hits == []


def test_every_cited_doc_exists() -> None:
    cited = {
        m.group(1)
        for p in SOURCES
        if p.is_file()
        for m in DOC_REF.finditer(p.read_text(errors="replace"))
    }
    assert {"contract.md", "method.md"} <= cited
    missing = sorted(c for c in cited if not ROOT.joinpath("docs", c).is_file())
    assert missing == []


def test_contract_states_the_conventions_the_code_uses() -> None:
    from cutpipe.core.camera import marker_corners
    from cutpipe.core.constants import GRAVITY_WORLD

    text = ROOT.joinpath("docs", "contract.md").read_text()
    assert "qw, qx, qy, qz" in text
    assert f"(0, 0, {GRAVITY_WORLD[2]:.2f})".replace("-", "−") in text
    c = marker_corners(2.0)
    assert c[0, :2].tolist() == [-1.0, 1.0] and "(−h, h), (h, h), (h, −h), (−h, −h)" in text
