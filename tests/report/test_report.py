"""Every artifact kind has a report page: PNG files and one index.html."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cutpipe.core.artifacts import Artifact
from cutpipe.core.kinds import KINDS
from cutpipe.report import PAGES, write_report
from cutpipe.report.figures_stages import Page
from cutpipe.report.page import fmt_value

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


# ---- issue 12: pictures a reader compares at a glance; the tables as HTML ----


class _Html(HTMLParser):
    """Tags with their attributes and the text inside them, in document order."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.tags: list[tuple[str, dict[str, str | None], tuple[str, ...]]] = []
        self.text: list[tuple[tuple[str, ...], str]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs), tuple(self.stack)))
        if tag not in ("img", "meta", "br"):
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if tag in self.stack:
            while self.stack.pop() != tag:
                pass

    def handle_data(self, data: str) -> None:
        if data.strip():
            self.text.append((tuple(self.stack), data.strip()))


def _page(small_store: dict[str, Artifact], name: str, tmp_path: Path) -> _Html:
    write_report(small_store[name], tmp_path / name, dpi=30)
    p = _Html()
    p.feed((tmp_path / name / "index.html").read_text())
    return p


@pytest.mark.parametrize("name", ["skill", "simulation", "demo", "calibration"])
def test_the_raw_report_is_behind_a_collapsed_section(
    name: str, small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    p = _page(small_store, name, tmp_path)
    pres = [stack for tag, _a, stack in p.tags if tag == "pre"]
    assert pres and all("details" in stack for stack in pres)
    assert all("open" not in a for tag, a, _s in p.tags if tag == "details")


def test_the_simulation_page_has_table_2_as_an_html_table(
    small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    from cutpipe.sim.summary import summarize

    s = summarize(small_store["simulation"])
    p = _page(small_store, "simulation", tmp_path)
    assert any("Table 2" in t for _s, t in p.text)
    rows = [a for tag, a, stack in p.tags if tag == "tr" and "table" in stack]
    failed = sum(1 for a in rows if a.get("class") == "failed")
    assert failed == sum(not r["success"] for r in s["runs"])
    cells = [t for stack, t in p.text if stack[-1:] == ("td",)]
    assert len(rows) >= len(s["runs"]) + 1 + 5  # head table, Table 2 head and one row per run
    for t in cells:  # rounded: never more decimals than 3, but for a figure below the
        if re.fullmatch(r"-?\d+\.\d+", t):  # resolution, which keeps two significant digits
            decimals = t.split(".")[1]
            small = abs(float(t)) < 0.05 and len(decimals.lstrip("0")) <= 2
            assert len(decimals) <= 3 or small, t
    for r in s["runs"]:  # the cut relative to the block is a share of it
        v = r["cut_length_block_pct"]
        assert v is not None and 0.0 <= v <= 100.0


def _axes_of(page: Page) -> list[tuple[str, Any]]:
    return [(stem, ax) for stem, fig, _c in page for ax in fig.axes if ax.get_visible()]


def _x_labelled(ax: Any) -> bool:
    """Its own x label, or the label of a stacked plot below it on the same x range."""
    return _labelled(ax, "x")


def _labelled(ax: Any, a: str) -> bool:
    """Its own label, or that of a plot in the same figure on the same (shared) range."""
    if getattr(ax, f"get_{a}label")():
        return True
    lim = getattr(ax, f"get_{a}lim")()
    return any(
        o is not ax
        and getattr(o, f"get_{a}label")()
        and np.allclose(getattr(o, f"get_{a}lim")(), lim, rtol=0.05)
        for o in ax.get_figure().axes
    )


@pytest.mark.parametrize("name", KINDS_BUILT)
def test_every_plot_labels_its_axes_with_units_and_geometry_is_to_scale(
    name: str, small_store: dict[str, Artifact]
) -> None:
    art = small_store[name]
    for stem, ax in _axes_of(PAGES[art.kind](art)):
        if not ax.has_data():
            continue
        where = f"{name}/{stem}: {ax.get_title()!r}"
        assert _x_labelled(ax), where
        if hasattr(ax, "get_zlabel"):  # 3-D: geometry, equal scales
            assert ax.get_ylabel() and ax.get_zlabel(), where
            spans = [np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())]
            assert np.allclose(spans, spans[0], rtol=1e-6), (where, spans)
            assert np.allclose(ax.get_box_aspect(), ax.get_box_aspect()[0]), where
            assert all(", m" in lbl for lbl in (ax.get_xlabel(), ax.get_ylabel())), where
        elif not any(t.get_text() for t in ax.get_yticklabels() if not _numeric(t.get_text())):
            assert _labelled(ax, "y"), where  # a numeric y axis says what and in which unit


def _numeric(text: str) -> bool:
    return bool(re.fullmatch(r"[−\-+]?[\d.]+(e[−\-+]?\d+)?", text.strip())) or not text.strip()


def test_the_simulation_overlays_both_controllers_on_one_scale(
    small_store: dict[str, Artifact],
) -> None:
    page = PAGES["simulation"](small_store["simulation"])
    for stem, ax in _axes_of(page):
        if not ax.has_data() or "Table 2" in ax.get_title() and stem != "simulation_table2":
            continue
        labels = {ln.get_label() for ln in ax.get_lines()}
        if stem == "simulation_table2":
            assert any("ivac" in lbl for lbl in labels) and any("position" in lbl for lbl in labels)
    fz = next(fig for stem, fig, _c in page if stem == "simulation_fz")
    ylims = {tuple(ax.get_ylim()) for ax in fz.axes if ax.get_visible()}
    assert len(ylims) == 1  # one scale over every offset and controller


def test_numbers_are_rounded_to_the_precision_of_their_unit() -> None:
    assert fmt_value(12.666, "mm") == "12.67"
    assert fmt_value(-0.04, "N") == "-0.04"  # below the resolution: two significant digits
    assert fmt_value(-0.0004, "N") == "-0.0004"
    assert fmt_value(-0.01, "mm") == "-0.01"
    assert fmt_value(-0.004, "mm") == "-0.004"
    assert fmt_value(-1e-9 + 0.0, "%") == "-1e-09"
    assert fmt_value(0.0, "N") == "0.0" and fmt_value(-0.0, "N") == "0.0"
    assert fmt_value(7, "") == "7" and fmt_value(None) == ""
