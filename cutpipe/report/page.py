"""A static report of one artifact: PNG files and one ``index.html`` (``cutpipe report``).

The folder is written to a temporary sibling and renamed into place; an
earlier report in the same folder is replaced only once the new one is
complete, and only if it is a report cutpipe wrote (it holds the marker file
:data:`cutpipe.core.outdir.REPORT_MARKER`); any other existing folder or file
is refused before anything is written.
"""

from __future__ import annotations

import html
import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.numfmt import fmt_value
from cutpipe.core.outdir import REPORT_MARKER, check_replaceable_folder, write_marker
from cutpipe.core.tmpfiles import old_path, sweep_own_temporaries, temp_path
from cutpipe.report.figures_learn import aligned_set_figures, skill_figures
from cutpipe.report.figures_sim import simulation_figures
from cutpipe.report.figures_stages import (
    Page,
    calibration_figures,
    demo_figures,
    recording_figures,
)

__all__ = ["PAGES", "ReportResult", "fmt_value", "simulation_table", "skill_table", "write_report"]

#: The report page of every artifact kind.
PAGES: dict[str, Callable[[Artifact], Page]] = {
    "recording": recording_figures,
    "calibration": calibration_figures,
    "demo": demo_figures,
    "aligned_set": aligned_set_figures,
    "skill": skill_figures,
    "simulation": simulation_figures,
}

#: Table 1 of the paper, as cutpipe names the figures: (key, label, unit, scale).
TABLE1 = (
    ("latent_dim", "latent dimension d", "", 1.0),
    ("explained_ratio", "explained variance ratio", "", 1.0),
    ("pe_avg_m", "PE_avg (reference vs demos)", "mm", 1e3),
    ("oe_avg_rad", "OE_avg (reference vs demos)", "deg", 57.29577951308232),
    ("pca_recon_m", "PCA reconstruction, position", "mm", 1e3),
    ("pca_recon_rad", "PCA reconstruction, orientation", "deg", 57.29577951308232),
    ("gmr_vs_mean_m", "GMR vs demo mean, position", "mm", 1e3),
    ("gmr_vs_mean_rad", "GMR vs demo mean, orientation", "deg", 57.29577951308232),
    ("n_components", "GMM components K", "", 1.0),
    ("n_basis", "DMP basis functions", "", 1.0),
    ("tau_s", "duration tau", "s", 1.0),
    ("rollout_rmse_m", "DMP rollout vs reference, position", "mm", 1e3),
    ("rollout_rmse_rad", "DMP rollout vs reference, orientation", "deg", 57.29577951308232),
    ("goal_error_m", "rollout end vs goal", "mm", 1e3),
)


@dataclass(frozen=True)
class ReportResult:
    """The report folder, its PNG files and the summary table (skills only)."""

    folder: Path
    pictures: list[Path]
    table: list[dict[str, Any]]


def skill_table(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows (label, chosen-d value, 1-D value, unit) of the Table 1 style summary."""
    one = summary.get("quality_1d", {})
    rows = []
    for key, label, unit, scale in TABLE1:
        if key not in summary:
            continue
        v, v1 = summary[key], one.get(key)
        rows.append(
            {
                "key": key,
                "label": label,
                "unit": unit,
                "value": v * scale if isinstance(v, float) else v,
                "value_1d": v1 * scale if isinstance(v1, float) else v1,
            }
        )
    return rows


def _fmt(v: Any, unit: str = "") -> str:
    return html.escape(fmt_value(v, unit))


#: Table 2 columns of the simulation page: (summary key or wrench axis, label, unit).
TABLE2 = (
    *((f"{a}.{s}", f"{a} {s}", "N") for a in ("fx", "fy", "fz") for s in ("max", "min", "mean")),
    ("peak_contact_force_n", "peak |F|", "N"),
    ("cut_length_block_pct", "cut, % of block", "%"),
    ("cut_length_pct", "cut, % of reference's", "%"),
    ("cut_depth_pct", "depth", "%"),
)


def simulation_table(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of Table 2, one per plate offset and controller (both controllers side by side)."""
    offsets = summary["plate_offsets_m"]
    rows = []
    for run in sorted(summary["runs"], key=lambda r: (r["offset_m"], r["controller"])):
        c, i = run["controller"], offsets.index(run["offset_m"])
        row: dict[str, Any] = {"offset_mm": run["offset_m"] * 1e3, "controller": c}
        for key, _label, _unit in TABLE2:
            if "." in key:
                axis, stat = key.split(".")
                row[key] = summary["table2"][c][axis][stat][i]
            else:
                row[key] = run.get(key)
        row["success"] = run["success"]
        row["stop_reason"] = run.get("stop_reason") or ""
        rows.append(row)
    return rows


def _table2_html(rows: list[dict[str, Any]]) -> str:
    head = "".join(f"<th>{html.escape(label)}, {unit}</th>" for _k, label, unit in TABLE2)
    out = [
        "<h2>Table 2: the wrench at the flange and the cut, per plate offset</h2>",
        "<table class='num'><tr><th>plate offset, mm</th><th>controller</th>"
        + head
        + "<th>result</th></tr>",
    ]
    for r in rows:
        cells = "".join(f"<td>{_fmt(r[k], unit)}</td>" for k, _label, unit in TABLE2)
        result = "ok" if r["success"] else f"failed {html.escape(r['stop_reason'])}".strip()
        cls = "" if r["success"] else " class='failed'"
        out.append(
            f"<tr{cls}><td>{r['offset_mm']:+.0f}</td><td>{html.escape(r['controller'])}</td>"
            f"{cells}<td>{result}</td></tr>"
        )
    out.append("</table>")
    return "\n".join(out)


def _html(
    art: Artifact,
    pics: list[tuple[str, str]],
    table: list[dict[str, Any]],
    table2: list[dict[str, Any]] | None = None,
    extra: str = "",
) -> str:
    m = art.manifest
    head = [
        ("kind", art.kind),
        ("schema version", m.get("schema_version")),
        ("cutpipe", m.get("cutpipe_version")),
        ("created", m.get("created")),
        ("content hash", art.content_hash[:16]),
    ]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>cutpipe report: {html.escape(art.path.name)}</title>",
        "<style>body{font-family:sans-serif;max-width:1250px;margin:1em auto;padding:0 1em}"
        "img{max-width:100%;border:1px solid #ddd}td,th{padding:2px 10px;text-align:left}"
        "table{border-collapse:collapse}tr:nth-child(even){background:#f4f4f4}"
        "table.num{font-size:13px}table.num td{text-align:right}tr.failed td{color:#b00}"
        "details{margin:1em 0}summary{cursor:pointer;font-weight:bold}</style>",
        "</head><body>",
        f"<h1>{html.escape(art.kind)} <code>{html.escape(art.path.name)}</code></h1>",
        "<table>" + "".join(f"<tr><th>{k}</th><td>{_fmt(v)}</td></tr>" for k, v in head),
        "</table>",
    ]
    if table:
        parts.append(
            "<h2>Table 1: the skill's quality</h2><table class='num'><tr><th>figure</th>"
            "<th>chosen d</th><th>d = 1 (paper)</th><th>unit</th></tr>"
        )
        for r in table:
            parts.append(
                f"<tr><td style='text-align:left'>{html.escape(r['label'])}</td>"
                f"<td>{_fmt(r['value'], r['unit'])}</td>"
                f"<td>{_fmt(r['value_1d'], r['unit'])}</td><td>{r['unit']}</td></tr>"
            )
        parts.append("</table>")
    if table2:
        parts.append(_table2_html(table2))
    if extra:
        parts.append(extra)
    for name, caption in pics:
        parts.append(f"<h2>{html.escape(caption)}</h2><img src='{name}' alt='{name}'>")
    report = json.dumps(art.report, indent=2, sort_keys=True, default=str)
    parts.append(
        "<details><summary>The run's report (raw JSON of the manifest)</summary>"
        f"<pre>{html.escape(report)}</pre></details></body></html>"
    )
    return "\n".join(parts) + "\n"


def write_report(art: Artifact, out: Path, dpi: int = 110) -> ReportResult:
    """Draw the artifact's page into ``out`` (PNG files and ``index.html``).

    Raises
    ------
    ArtifactError
        An artifact of a kind that has no page.
    """
    if art.kind not in PAGES:
        raise ArtifactError(f"{art.path}: no report page for artifacts of kind {art.kind}")
    out = Path(os.path.abspath(out))
    check_replaceable_folder(out, REPORT_MARKER, "report folder")
    sweep_own_temporaries(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(out)
    tmp.mkdir()
    try:
        pics = []
        for stem, fig, caption in PAGES[art.kind](art):
            fig.savefig(tmp / f"{stem}.png", dpi=dpi)
            pics.append((f"{stem}.png", caption))
        table: list[dict[str, Any]] = []
        if art.kind == "skill":
            from cutpipe.learn.summary import summarize

            table = skill_table(summarize(art))
        table2: list[dict[str, Any]] = []
        extra = ""
        if art.kind == "simulation":
            from cutpipe.report.vic_page import vic_html
            from cutpipe.sim.summary import summarize as sim_summary

            s = sim_summary(art)
            table2 = simulation_table(s) if s["runs"] else []
            extra = vic_html(s["vic"], fmt_value)
        (tmp / "index.html").write_text(_html(art, pics, table, table2, extra))
        write_marker(tmp, REPORT_MARKER, artifact=art.path.name, content_hash=art.content_hash)
        if out.exists():
            check_replaceable_folder(out, REPORT_MARKER, "report folder")
            old = old_path(out)
            out.rename(old)
            shutil.rmtree(old, ignore_errors=True)
        os.rename(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return ReportResult(out, [out / p for p, _ in pics], table)
