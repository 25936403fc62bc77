"""The variable-impedance tables of a simulation's report page: the ``--controller`` runs with
their passivity figures, and Wu & Billard's Tables I–III and Fig. 12 (as the summary gives them,
:func:`cutpipe.sim.summary.vic_summary`)."""

from __future__ import annotations

import html
from collections.abc import Callable, Sequence
from typing import Any

from cutpipe.sim.vic_columns import RUNS, TABLE1, TABLE2

__all__ = ["vic_html"]

Fmt = Callable[[Any, str], str]


def _head(cols: Sequence[tuple[str, str, str]], first: Sequence[str], last: str) -> str:
    cells = "".join(f"<th>{html.escape(h)}{', ' + u if u else ''}</th>" for _k, h, u in cols)
    lead = "".join(f"<th>{html.escape(h)}</th>" for h in first)
    return f"<table class='num'><tr>{lead}{cells}<th>{last}</th></tr>"


def _row(lead: Sequence[str], r: dict[str, Any], cols: Sequence[Any], fmt: Fmt, ok: bool,
         last: str) -> str:  # fmt: skip
    cls = "" if ok else " class='failed'"
    cells = "".join(f"<td>{html.escape(fmt(r[k], u))}</td>" for k, _h, u in cols)
    lead_cells = "".join(f"<td style='text-align:left'>{html.escape(x)}</td>" for x in lead)
    return f"<tr{cls}>{lead_cells}{cells}<td>{html.escape(last)}</td></tr>"


def _result(r: dict[str, Any]) -> str:
    return "ok" if r["success"] else f"failed {r.get('stop_reason') or ''}".strip()


def vic_html(v: dict[str, Any] | None, fmt: Fmt) -> str:
    """The HTML of the tables; empty without torque-level runs. ``fmt(value, unit)`` rounds."""
    if not v:
        return ""
    out = [
        "<h2>Variable-impedance controllers (Wu &amp; Billard), torque-level loop at "
        f"{float(v.get('rate_hz', 0.0)):.0f} Hz</h2>"
    ]
    wall = v.get("wall_s") or {}
    if wall:
        took = ", ".join(f"{html.escape(k)} {float(s):.0f} s" for k, s in wall.items())
        out.append(f"<p>Time taken: {took}. Every run passive: {v['passive']}.</p>")
    if v["runs"]:
        out.append("<h3>The runs, one per plate (and tissue) offset, with their passivity</h3>")
        out.append(_head(RUNS, ("controller", "offset, mm"), "passive</th><th>result"))
        for r in v["runs"]:
            lead = (r["controller"], f"{r['offset_m'] * 1e3:+.0f}")
            tail = f"{'yes' if r['passive'] else 'NO'}</td><td>{html.escape(_result(r))}"
            row = _row(lead, r, RUNS, fmt, r["success"], "")
            out.append(row.replace("<td></td></tr>", f"<td>{tail}</td></tr>"))
        out.append("</table>")
    if v["table1"]:
        out.append("<h3>Table I: the five controllers on two tissues (means over the trials; "
                   "peak: the largest in the approach and penetration)</h3>")  # fmt: skip
        out.append(_head(TABLE1, ("controller", "hardness G, N/m"), "all passive"))
        for r in v["table1"]:
            lead = (r["controller"], f"{r['hardness_n_m']:.0f}")
            ok = r["success_pct"] >= 100.0
            out.append(_row(lead, r, TABLE1, fmt, ok, "yes" if r["passive"] else "NO"))
        out.append("</table>")
    if v["table2"]:
        out.append("<h3>Table II: the vertical (normal) force in the cut, per trial</h3>")
        out.append(_head(TABLE2, ("controller", "hardness G, N/m", "trial"), "result"))
        for r in v["table2"]:
            lead3 = (r["controller"], f"{r['hardness_n_m']:.0f}", str(r["trial"]))
            out.append(_row(lead3, r, TABLE2, fmt, r["success"], _result(r)))
        out.append("</table>")
    if v["table3"]:
        out.append("<h3>Table III: the surface above, at and below the expected height, with "
                   "(ffbvi+dsmod+va) and without VA (ffbvi+dsmod)</h3>")  # fmt: skip
        out.append("<table class='num'><tr><th>controller</th><th>surface, mm</th>"
                   "<th>peak penetration force per trial, N</th><th>success, %</th>"
                   "<th>largest peak / at the expected height</th></tr>")  # fmt: skip
        for r in v["table3"]:
            peaks = " ".join("fail" if p is None else fmt(float(p), "N") for p in r["peak_n"])
            cls = "" if r["success_pct"] >= 100.0 else " class='failed'"
            ratio = "" if r["ratio"] is None else f"{float(r['ratio']):.2f}×"
            out.append(
                f"<tr{cls}><td style='text-align:left'>{html.escape(r['controller'])}</td>"
                f"<td>{r['offset_m'] * 1e3:+.0f}</td><td>{peaks}</td>"
                f"<td>{fmt(float(r['success_pct']), '%')}</td><td>{ratio}</td></tr>"
            )
        out.append("</table>")
    if v["fig12"]:
        out.append("<h3>Fig. 12: a push, mid-approach and mid-cut</h3>")
        out.append("<table class='num'><tr><th>push in</th><th>push, N</th><th>from, s</th>"
                   "<th>for, s</th><th>disturbances</th><th>return error, mm</th>"
                   "<th>the cut</th></tr>")  # fmt: skip
        for r in v["fig12"]:
            start = "" if r["push_start_s"] is None else fmt(float(r["push_start_s"]), "s")
            err = r["return_error_max_mm"]
            out.append(
                f"<tr{'' if r['success'] else ' class=failed'}>"
                f"<td style='text-align:left'>{html.escape(r['push_mode'])}</td>"
                f"<td>{fmt(r['push_force_n'], 'N')}</td>"
                f"<td>{start}</td><td>{fmt(r['push_duration_s'], 's')}</td>"
                f"<td>{r['disturbances']}</td><td>{'' if err is None else fmt(err, 'mm')}</td>"
                f"<td>{'completes' if r['success'] else html.escape(_result(r))}</td></tr>"
            )
        out.append("</table>")
    return "\n".join(out)
