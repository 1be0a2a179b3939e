"""``report.html``: one self-contained file to open and forward, offline.

The verdict at the top, the findings sorted by severity, a plan of the bays coloured by status,
the component counts, the design-compliance table where a design was given, and a 3D view of
the as-built model over a downsampled cloud (three.js, vendored in ``_vendor``, inlined with
the data: no network). Every string that came from an input file is escaped.
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Report, Tube, mesh_scaffold
from scaffscan.report._files import write_text_atomic
from scaffscan.report._labels import label_points
from scaffscan.report._status import (
    SEVERITY_ORDER,
    STATUS_CODES,
    Place,
    component_statuses,
    places,
    verdict,
)
from scaffscan.typing import FloatArray, RngLike

__all__ = ["MAX_VIEW_POINTS", "render_html", "write_html"]

MAX_VIEW_POINTS = 150_000
"""Points of the cloud drawn in the 3D view at most (a uniform random subset)."""

_COLOURS = {
    "ok": "#2e9e45",
    "safe": "#2e9e45",
    "finding": "#f07500",
    "unsafe": "#e01f1f",
    "missing": "#e01f1f",
    "not_observed": "#7048e8",
    "incomplete": "#7048e8",
    "not_checked": "#868e96",
}

_CSS = """
body{font:14px/1.45 system-ui,sans-serif;margin:0;color:#1d2125;background:#fff}
main{max-width:1200px;margin:0 auto;padding:16px 24px}
h1{font-size:22px;margin:8px 0} h2{font-size:17px;margin:24px 0 8px}
.verdict{padding:14px 18px;border-radius:6px;color:#fff;font-size:20px;font-weight:600}
.verdict small{display:block;font-size:14px;font-weight:400}
table{border-collapse:collapse;width:100%;font-size:13px}
th,td{border-bottom:1px solid #dee2e6;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#f1f3f5} td.n{text-align:right;font-variant-numeric:tabular-nums}
tr[data-place]{cursor:pointer} tr[data-place]:hover{background:#fff4e6}
tr.picked{background:#ffe8cc}
.sev-critical{color:#c92a2a;font-weight:600}.sev-major{color:#e8590c;font-weight:600}
#view{width:100%;height:520px;border:1px solid #ced4da;border-radius:4px;background:#f4f5f7}
.legend span{display:inline-block;margin-right:14px}
.legend i{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:4px;
vertical-align:-1px}
.meta{color:#495057;font-size:12px} svg{max-width:100%;height:auto;border:1px solid #ced4da}
"""


def _e(value: Any) -> str:
    """Escape text for HTML (None as an em dash)."""
    return "—" if value is None else html.escape(str(value), quote=True)


def _num(v: Any, unit: str | None = None) -> str:
    if v is None:
        return "—"
    text = str(v)
    if isinstance(v, float):
        text = f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"
    return _e(f"{text} {unit}" if unit else text)


def _b64(a: np.ndarray[Any, Any]) -> str:
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def _json_for_script(doc: Any) -> str:
    """JSON that cannot close its ``<script>`` element."""
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _origin(report: Report, cloud: PointCloud | None) -> FloatArray:
    """A rounded centre for the 3D view's float32 coordinates (site grids are 10^5 m away)."""
    pts = [c.shape.centre for c in report.model.components]
    if pts:
        centre = np.mean(pts, axis=0)
    elif cloud is not None and len(cloud):
        centre = cloud.xyz.mean(axis=0)
    else:
        centre = np.zeros(3)
    return np.asarray(np.round(np.asarray(centre, dtype=np.float64)), dtype=np.float64)


def _view_data(
    report: Report,
    cloud: PointCloud | None,
    marks: Sequence[Place],
    *,
    max_points: int,
    rng: RngLike,
) -> dict[str, Any]:
    origin = _origin(report, cloud)
    model = report.model
    statuses = component_statuses(report)
    doc: dict[str, Any] = {
        "origin": origin.tolist(),
        "component_status": [STATUS_CODES[s] for s in statuses],
        "places": [
            {"key": p.key, "status": p.status, "location": (p.location - origin).tolist()}
            for p in marks
        ],
    }
    bay_status = {b["bay"]: b["status"] for b in report.extra.get("status", {}).get("bays", [])}
    doc["bays"] = [
        {
            "id": b.id,
            "status": bay_status.get(b.id, "not_observed"),
            "corners": (b.corners - origin).tolist(),
        }
        for b in model.bays
    ]
    if len(model):
        mesh = mesh_scaffold(model, tube_sections=10)
        vcomp = np.full(len(mesh.vertices), -1, dtype=np.int32)
        vcomp[mesh.faces.ravel()] = np.repeat(mesh.face_component, 3)
        doc["mesh"] = {
            "position": _b64((mesh.vertices - origin).astype(np.float32)),
            "index": _b64(mesh.faces.astype(np.uint32)),
            "component": _b64(vcomp),
        }
    if cloud is not None and len(cloud):
        gen = np.random.default_rng(rng)
        n = len(cloud)
        pick = np.sort(gen.choice(n, size=max_points, replace=False)) if n > max_points else None
        xyz = cloud.xyz if pick is None else cloud.xyz[pick]
        comp = label_points(model, xyz, rng=gen)
        code = np.array([STATUS_CODES[s] for s in statuses] + [0], dtype=np.uint8)
        status = code[np.where(comp >= 0, comp, len(model))]
        doc["cloud"] = {
            "position": _b64((xyz - origin).astype(np.float32)),
            "status": _b64(status),
            "n_input": n,
        }
    return doc


def _plan_svg(report: Report, marks: Sequence[Place]) -> str:
    """The bays from above, filled by status, with the tubes' plan lines and the places."""
    model = report.model
    xy: list[FloatArray] = [b.corners[:, :2] for b in model.bays]
    xy += [np.asarray(c.shape.axis)[:, :2] for c in model.components if isinstance(c.shape, Tube)]
    if not xy:
        return "<p>No scaffold was extracted, so there is no plan to draw.</p>"
    allxy = np.vstack(xy)
    lo, hi = allxy.min(axis=0) - 0.5, allxy.max(axis=0) + 0.5
    span = max(float((hi - lo).max()), 1.0)
    scale = 900.0 / span
    width, height = (hi - lo) * scale

    def p(pt: Any) -> str:
        return f"{(pt[0] - lo[0]) * scale:.1f},{(hi[1] - pt[1]) * scale:.1f}"

    bay_status = {b["bay"]: b["status"] for b in report.extra.get("status", {}).get("bays", [])}
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width:.0f} {height:.0f}" '
        f'width="{width:.0f}" height="{height:.0f}" role="img" aria-label="plan of the bays">'
    ]
    for b in model.bays:
        st = bay_status.get(b.id, "not_observed")
        pts = " ".join(p(c) for c in b.corners[:, :2])
        centre = b.corners[:, :2].mean(axis=0)
        parts.append(
            f'<polygon points="{pts}" fill="{_COLOURS.get(st, "#868e96")}" fill-opacity="0.35" '
            f'stroke="{_COLOURS.get(st, "#868e96")}" stroke-width="2"><title>{_e(b.id)}: '
            f"{_e(st)}</title></polygon>"
        )
        x, y = p(centre).split(",")
        parts.append(
            f'<text x="{x}" y="{y}" font-size="14" text-anchor="middle">{_e(b.id)} {_e(st)}</text>'
        )
    for c in model.components:
        if isinstance(c.shape, Tube) and c.kind != "upright":
            a, b2 = c.shape.axis[:, :2]
            (x1, y1), (x2, y2) = p(a).split(","), p(b2).split(",")
            parts.append(
                f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="#495057" stroke-width="1"/>'
            )
    for c in model.of_kind("upright"):
        x, y = p(c.shape.centre).split(",")
        parts.append(f'<circle cx="{x}" cy="{y}" r="3" fill="#212529"/>')
    for i, m in enumerate(marks):
        x, y = p(m.location).split(",")
        parts.append(
            f'<circle cx="{x}" cy="{y}" r="6" fill="none" stroke="{_COLOURS[m.status]}" '
            f'stroke-width="2.5" data-place="{i}"><title>{_e(m.title)}</title></circle>'
        )
    parts.append("</svg>")
    return "".join(parts)


def _findings_table(report: Report, index: Mapping[str, int]) -> str:
    if "rules" not in report.extra:
        return "<p>No rule pack was run (--no-rules): nothing was judged.</p>"
    if not report.findings:
        return "<p>No finding.</p>"
    order = sorted(
        range(len(report.findings)),
        key=lambda i: (SEVERITY_ORDER.get(report.findings[i].severity.value, 9), i),
    )
    rows = []
    for i in order:
        f = report.findings[i]
        where = f.bay if f.lift is None else f"{f.bay or '—'} lift {f.lift}"
        rows.append(
            f'<tr data-place="{index[f"F{i}"]}"><td class="sev-{_e(f.severity.value)}">'
            f"{_e(f.severity.value)}</td><td>{_e(f.defect)}</td><td>{_e(where)}</td>"
            f"<td>{_e(f.clause)}</td><td class='n'>{_num(f.measured, f.unit)}</td>"
            f"<td class='n'>{_num(f.limit, f.unit)}</td><td>{_e(f.message)}</td></tr>"
        )
    head = (
        "<tr><th>severity</th><th>defect</th><th>where</th><th>clause</th><th>measured</th>"
        "<th>limit</th><th>what</th></tr>"
    )
    return f'<table id="findings">{head}{"".join(rows)}</table>'


def _counts_table(report: Report) -> str:
    counts = report.model.counts()
    if not counts:
        return "<p>No component was found.</p>"
    rows = "".join(f"<tr><td>{_e(k)}</td><td class='n'>{n}</td></tr>" for k, n in counts.items())
    return f'<table id="counts"><tr><th>kind</th><th>found</th></tr>{rows}</table>'


_SUMMARY_COLS = ("design", "detected", "matched", "present", "deviates", "missing", "not_observed")


def _compliance_tables(report: Report, index: Mapping[str, int]) -> str:
    comp = report.extra.get("compliance")
    if not isinstance(comp, Mapping):
        return ""
    out = [f"<h2>Design compliance</h2><p class='meta'>against {_e(comp.get('design'))}"]
    if comp.get("n_inliers") is not None:
        rmse = comp.get("rmse")
        rmse_mm = "—" if rmse is None else f"{float(rmse) * 1000:.1f} mm"
        out.append(
            f"; aligned on {_e(comp.get('n_inliers'))} of {_e(comp.get('n_design_uprights'))} "
            f"uprights, rmse {_e(rmse_mm)}"
        )
    out.append("</p>")
    head = "".join(f"<th>{c.replace('_', ' ')}</th>" for c in _SUMMARY_COLS)
    rows = "".join(
        f"<tr><td>{_e(r.get('kind'))}</td>"
        + "".join(f"<td class='n'>{_e(r.get(c))}</td>" for c in _SUMMARY_COLS)
        + "</tr>"
        for r in comp.get("summary", [])
    )
    out.append(f'<table id="compliance-summary"><tr><th>kind</th>{head}</tr>{rows}</table>')
    items = []
    for i, it in enumerate(comp.get("items", [])):
        if it.get("status") == "present":
            continue
        key = f"C{i}"
        attr = f' data-place="{index[key]}"' if key in index else ""
        dev = ", ".join(f"{k} {v:.3g}" for k, v in (it.get("deviation") or {}).items())
        items.append(
            f"<tr{attr}><td>{_e(it.get('status'))}</td><td>{_e(it.get('kind'))}</td>"
            f"<td>{_e(it.get('design_id'))}</td><td>{_e(it.get('as_built'))}</td>"
            f"<td>{_e(it.get('bay'))}</td><td>{_e(it.get('lift'))}</td><td>{_e(dev or None)}</td>"
            f"<td>{_e(it.get('message'))}</td></tr>"
        )
    if items:
        out.append(
            "<h3>What is not as designed</h3><table id='compliance-items'><tr><th>status</th>"
            "<th>kind</th><th>drawing</th><th>scan</th><th>bay</th><th>lift</th>"
            f"<th>deviation</th><th>what</th></tr>{''.join(items)}</table>"
        )
    return "".join(out)


def _legend() -> str:
    names = (
        ("ok", "ok"),
        ("finding", "finding"),
        ("missing", "missing"),
        ("not observed", "not_observed"),
    )
    spans = "".join(f'<span><i style="background:{_COLOURS[k]}"></i>{n}</span>' for n, k in names)
    none = '<span><i style="background:#9ea3ab"></i>no component</span>'
    return f'<p class="legend">{spans}{none}</p>'


def _asset(name: str) -> str:
    return resources.files("scaffscan.report").joinpath(name).read_text("utf-8")


def render_html(
    report: Report,
    *,
    cloud: PointCloud | None = None,
    max_points: int = MAX_VIEW_POINTS,
    rng: RngLike = 0,
) -> str:
    """The report as one self-contained HTML page.

    Parameters
    ----------
    report : Report
        An inspection report (see :func:`scaffscan.pipeline.inspect`).
    cloud : PointCloud, optional
        The scan, in the report's frame (the input frame, metres); a random subset of at most
        ``max_points`` is drawn, coloured by the status of the component each point shows.
    max_points : int
        Points of the cloud drawn at most.
    rng : int or Generator
        Seeds the subset and the point labelling.

    Returns
    -------
    str
        The page: the data and three.js inlined, no network needed.
    """
    if not isinstance(report, Report):
        raise InvalidInputError(f"expected a Report; got {type(report).__name__}")
    if max_points < 1:
        raise InvalidInputError(f"max_points must be at least 1; got {max_points}")
    marks = places(report)
    index = {m.key: i for i, m in enumerate(marks)}
    v = verdict(report)
    data = _view_data(report, cloud, marks, max_points=max_points, rng=rng)
    src = "—" if report.input is None else report.input.path
    n_in = None if report.input is None else f"{report.input.n_points:,} points"
    words = {
        "safe": "SAFE: every bay was judged safe from the scan",
        "unsafe": "UNSAFE: at least one bay fails a rule",
        "incomplete": "INCOMPLETE: the scan does not show every bay; inspect the rest in person",
        "not_checked": "NOT CHECKED: no rule pack was run",
    }
    pack = report.extra.get("rules", {})
    pack_name = pack.get("name") or pack.get("id") if isinstance(pack, Mapping) else None
    notes = "".join(f"<li>{_e(n)}</li>" for n in report.extra.get("notes", []))
    n_view = data.get("cloud", {}).get("n_input")
    shown = min(n_view, max_points) if n_view else 0
    body = f"""<main>
<h1>Scaffold inspection: {_e(Path(src).name if src != "—" else src)}</h1>
<p class="meta">scan {_e(src)} ({_e(n_in)}); rule pack {_e(pack_name)}</p>
<div class="verdict" id="verdict" data-verdict="{v.verdict}"
 style="background:{_COLOURS[v.verdict]}">
{_e(words[v.verdict])}<small>{v.n_bays} bays: {v.n_judged} judged ({v.n_safe} safe,
{v.n_unsafe} unsafe), {v.n_not_observed} not observed; {len(report.findings)} findings</small></div>
{f"<h2>Notes</h2><ul>{notes}</ul>" if notes else ""}
<h2>Findings</h2>{_findings_table(report, index)}
<h2>Plan</h2>{_plan_svg(report, marks)}
<h2>3D view</h2>{_legend()}
<p class="meta">as-built model{f" over {shown:,} of {n_view:,} scan points" if n_view else ""};
drag to turn, scroll to zoom; click a finding to fly there.</p>
<div id="view"></div>
<h2>Components</h2>{_counts_table(report)}
{_compliance_tables(report, index)}
<p class="meta">written by scaffscan; coordinates in the scan's frame, metres; 3D view
relative to {_e(", ".join(f"{x:.0f}" for x in data["origin"]))}.</p>
</main>"""
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width,initial-scale=1'>"
        f"<title>scaffscan report: {_e(v.verdict)}</title><style>{_CSS}</style></head><body>"
        f"{body}\n<script type='application/json' id='scaffscan-data'>{_json_for_script(data)}"
        f"</script>\n<script>{_asset('_vendor/three.min.js')}</script>\n"
        f"<script>{_asset('_viewer.js')}</script>\n</body></html>\n"
    )


def write_html(
    report: Report,
    path: str | os.PathLike[str],
    *,
    cloud: PointCloud | None = None,
    max_points: int = MAX_VIEW_POINTS,
    rng: RngLike = 0,
) -> Path:
    """Write :func:`render_html` to ``path`` atomically (a temporary name, then a rename)."""
    target = Path(path)
    write_text_atomic(target, render_html(report, cloud=cloud, max_points=max_points, rng=rng))
    return target
