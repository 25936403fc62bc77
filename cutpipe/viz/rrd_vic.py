"""The rerun view of a simulation's variable-impedance runs (schema v3): per trial the knife's
height, the vertical force, the energy tank and the controller's mode; the push of Fig. 12;
Tables I–III as a text document."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.core.numfmt import fmt_value
from cutpipe.sim.summary import vic_summary
from cutpipe.sim.vic_columns import TABLE1, TABLE2
from cutpipe.viz.rrd_common import send_scalars

__all__ = ["log_vic", "vic_markdown"]

_KEYS = ("experiment", "controller", "hardness_n_m", "offset_m", "trial")


def _name(r: dict[str, Any]) -> str:
    """An entity name of a trial: no "+" or "-" signs, which rerun would escape."""
    c = str(r["controller"]).replace("+", "_")
    off = f"{'m' if r['offset_m'] < 0 else 'p'}{abs(r['offset_m']) * 1e3:.0f}mm"
    return f"{r['experiment']}/{c}_G{r['hardness_n_m']:.0f}_{off}_{r['trial']}"


def _num(v: Any, d: int) -> str:
    return "-" if v is None else f"{float(v):.{d}f}"


def vic_markdown(v: dict[str, Any]) -> str:
    """Tables I–III and Fig. 12 as markdown (N, %, mm at their report precision)."""
    out = [f"# Variable-impedance runs, torque loop {float(v.get('rate_hz', 0)):.0f} Hz", ""]
    for key, title, lead, cols in (
        ("table1", "Table I", ("controller", "G N/m"), TABLE1),
        ("table2", "Table II (normal force in the cut)", ("controller", "G N/m", "trial"), TABLE2),
    ):
        if not v[key]:
            continue
        heads = [*lead, *(f"{h} {u}".strip() for _k, h, u in cols)]
        out += [f"## {title}", "", "| " + " | ".join(heads) + " |", "|---" * len(heads) + "|"]
        for r in v[key]:
            cells = [str(r["controller"]), f"{r['hardness_n_m']:.0f}"]
            cells += [str(r["trial"])] if "trial" in lead else []
            cells += [fmt_value(r[k], u) for k, _h, u in cols]
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    if v["table3"]:
        out += ["## Table III", "", "| controller | surface mm | peak penetration F per trial N | "
                "success % |", "|---|---|---|---|"]  # fmt: skip
        out += [
            f"| {r['controller']} | {r['offset_m'] * 1e3:+.0f} | "
            + " ".join("fail" if p is None else f"{p:.1f}" for p in r["peak_n"])
            + f" | {r['success_pct']:.0f} |"
            for r in v["table3"]
        ] + [""]
    if v["fig12"]:
        out += ["## Fig. 12", "", "| push in | return error mm | the cut |", "|---|---|---|"]
        out += [
            f"| {r['push_mode']} | {_num(r['return_error_max_mm'], 2)} | "
            f"{'completes' if r['success'] else 'fails'} |"
            for r in v["fig12"]
        ]
    return "\n".join(out)


def log_vic(rec: rr.RecordingStream, art: Artifact, root: str) -> list[rrb.View]:
    """The views of the torque-level trials; [] for a simulation without them."""
    v = vic_summary(art)
    if v is None:
        return []
    runs = art.table("vic_runs").to_pylist()
    tr = {k: np.asarray(c) for k, c in art.table("vic_traces").to_pydict().items()}
    base = f"{root}/vic"
    for r in runs:
        sel = np.ones(len(tr["t"]), dtype=bool)
        for k in _KEYS:
            sel &= tr[k] == r[k]
        t, n = tr["t"][sel].astype(np.float64), _name(r)
        label = (f"{r['controller']} {r['experiment']} #{r['trial']}",)
        send_scalars(rec, f"{base}/z_mm/{n}", t, 1e3 * tr["z"][sel], label)
        send_scalars(rec, f"{base}/fz/{n}", t, tr["fz"][sel], label)
        send_scalars(rec, f"{base}/tank/{n}", t, tr["tank_j"][sel], label)
        send_scalars(rec, f"{base}/mode/{n}", t, tr["mode"][sel].astype(np.float64), label)
        if r["push_start_s"] is not None:
            on = (t >= r["push_start_s"]) & (t < r["push_start_s"] + r["push_duration_s"])
            send_scalars(rec, f"{base}/push/{n}", t, np.where(on, r["push_force_n"], 0.0), label)
    rec.log(
        f"{base}/tables",
        rr.TextDocument(vic_markdown(v), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    views: list[rrb.View] = [
        rrb.TimeSeriesView(origin=f"{base}/z_mm", name="VIC: flange height, mm"),
        rrb.TimeSeriesView(origin=f"{base}/fz", name="VIC: fz (tissue on knife, W), N"),
        rrb.TimeSeriesView(origin=f"{base}/tank", name="VIC: energy tank, J"),
        rrb.TimeSeriesView(
            origin=f"{base}/mode", name="VIC: mode 0 approach 1 cut 2 return 3 leave"
        ),
    ]
    if any(r["push_start_s"] is not None for r in runs):
        views.append(rrb.TimeSeriesView(origin=f"{base}/push", name="Fig. 12: push, N"))
    views.append(rrb.TextDocumentView(origin=f"{base}/tables", name="Tables I-III, Fig. 12"))
    return views
