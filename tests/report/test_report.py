"""Every artifact kind has a report page: PNG files and one index.html."""

from __future__ import annotations

from pathlib import Path

import pytest

from cutpipe.core.artifacts import Artifact
from cutpipe.core.schemas import KINDS
from cutpipe.report import PAGES, write_report

KINDS_BUILT = (
    "recording",
    "calibration_recording",
    "calibration",
    "demo",
    "aligned_set",
    "skill",
    "simulation",
)


def test_every_kind_has_a_page() -> None:
    assert set(PAGES) >= set(KINDS)


@pytest.mark.parametrize("name", KINDS_BUILT)
def test_report_writes_pngs_and_an_index(
    name: str, small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    result = write_report(small_store[name], tmp_path / "rep", dpi=40)
    assert result.pictures
    for png in result.pictures:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    index = (tmp_path / "rep" / "index.html").read_text()
    for png in result.pictures:
        assert f"src='{png.name}'" in index


def test_skill_report_has_the_table_1_summary(
    small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    result = write_report(small_store["skill"], tmp_path / "rep", dpi=40)
    keys = {r["key"] for r in result.table}
    assert {"pe_avg_m", "oe_avg_rad", "explained_ratio", "rollout_rmse_m"} <= keys
    assert "PE_avg" in (tmp_path / "rep" / "index.html").read_text()


def test_report_replaces_an_earlier_report(
    small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    out = tmp_path / "rep"
    write_report(small_store["skill"], out, dpi=40)
    write_report(small_store["demo"], out, dpi=40)
    assert not (out / "fig3_gmm_gmr.png").exists()
    assert (out / "demo.png").exists()
