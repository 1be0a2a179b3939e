"""Sheeting benchmark: scaffolds with tarpaulins and debris netting, scanned from the ground.

Each case is a simulated scaffold (:func:`scaffscan.synth.generate_scaffold`) with sheets on its
outer face (:func:`scaffscan.synth.draw_sheeting`: edges at random, half of them exactly on
upright lines, part of the face or all of it, opaque or see-through netting), scanned by the
terrestrial scanner from one of two plans: ``front`` (the default front stations only) or
``front+ends`` (two more stations looking at the end frames), inspected blind with the ``en``
pack and scored against the truth:

- ``bays_in_report``: share of the truth's bays with a report bay at their place (centres within
  a quarter of the bay's length and 0.2 m across);
- ``sheeted_ok``: share of sheeted truth bays (an opaque sheet over at least half of the outer
  face) that the report has and holds ``not_observed``, or judges from points that show them (its
  frame seen at least ``CheckParams.placed_seen`` at every lift) with the truth's verdict (the
  scenes have no defect: ``safe``);
- ``false_critical``: critical findings (the scenes have no defect, so every one is false);
- ``too_long``: report ledgers, guardrails and transoms longer than the truth's longest member
  (plus 5 cm);
- tube F1 over the observable truth (:func:`scaffscan.evaluate.evaluate`);
- sheets: the truth's sheets the scan shows (at least ``SHEET_SEEN`` m2 of 10 cm cells in the
  sheet's outline holding a point within 3 cm of its plane: the smallest surface the detector
  is asked for; an end sheet behind the front one may show less) against the report's
  ``sheeting`` components. Sheets that touch edge to edge in one plane (a gap of at most
  ``SHEET_TOUCH``) are one region for this, as no scan can tell them apart. A region is found
  where one report sheet, in its plane (normals within 18 degrees, 0.3 m off it at most),
  covers at least half of its seen cells and lies at least half inside it (one report sheet
  finds one region); a report sheet lying at least half inside no region is false.

The first case is the issue's: a tarp over the two middle bays of a four-bay scaffold, edges on
the upright lines, scanned from the front only. ``TUNED`` cases are those the thresholds were set
on; ``HELD_OUT`` cases (other seeds and layouts) were never looked at while tuning; both are
reported apart. The bad-input case is a scan that is all sheeting (the scaffold behind an opaque
sheet on every face and the front, seen by no ray): the report must hold no ``safe`` bay, say
why in its notes and name the sheeting; its columns say how many of the truth's bays the bays
placed behind the sheets stand at (all ``not_observed``).

Run: ``python benchmarks/bench_sheeting.py`` (``--quick``: the issue's case, one tuned and one
held-out case, and the bad input). Writes ``results/bench_sheeting.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state
from scaffscan.evaluate import evaluate, points_per_component
from scaffscan.model import Board, ComponentKind, ScaffoldModel, Tube
from scaffscan.pipeline import inspect
from scaffscan.rules import CheckParams
from scaffscan.synth import (
    Sheeting,
    build_site,
    default_stations,
    draw_sheeting,
    generate_scaffold,
    scan_tls,
)

RESULTS = Path(__file__).resolve().parent / "results"
RESOLUTION_DEG = 0.1
SHEET_SEEN = 1.0
"""Square metres of a truth sheet the scan must show for it to be scored."""
SHEET_TOUCH = 0.1
"""Truth sheets in one plane this close (metres) edge to edge are one region."""
_SHEET_CELL = 0.1


@dataclass(frozen=True)
class Case:
    """One scene: a layout, its sheets (``issue``: the issue's tarp; else drawn from ``seed``)
    and a scanning plan."""

    name: str
    n_bays: int
    n_lifts: int
    seed: int
    plan: str  # "front" or "front+ends"
    bay_length: float = 2.07
    issue: bool = False
    all_sheeted: bool = False
    quick: bool = False


TUNED: tuple[Case, ...] = (
    Case("issue-tarp-b2b3-front", 4, 2, 3, "front", issue=True, quick=True),
    Case("t-3x2-front", 3, 2, 11, "front", quick=True),
    Case("t-4x2-ends", 4, 2, 12, "front+ends"),
    Case("t-5x1-front", 5, 1, 13, "front"),
    Case("t-4x3-ends", 4, 3, 14, "front+ends"),
    Case("t-5x2-front", 5, 2, 16, "front"),
    Case("t-4x2-ends-b", 4, 2, 17, "front+ends"),
    Case("t-3x2-ends", 3, 2, 18, "front+ends"),
    Case("t-6x2-front", 6, 2, 19, "front"),
    Case("t-4x1-front", 4, 1, 20, "front"),
    Case("t-5x2-front-257", 5, 2, 21, "front", bay_length=2.57),
    Case("t-4x2-front-157", 4, 2, 22, "front", bay_length=1.57),
    Case("t-5x2-front-b", 5, 2, 23, "front"),
    Case("t-4x2-ends-c", 4, 2, 24, "front+ends"),
)
HELD_OUT: tuple[Case, ...] = (
    Case("h-4x2-front", 4, 2, 101, "front", quick=True),
    Case("h-3x3-ends", 3, 3, 102, "front+ends"),
    Case("h-5x2-front", 5, 2, 103, "front"),
    Case("h-6x1-ends", 6, 1, 104, "front+ends"),
    Case("h-4x2-ends", 4, 2, 105, "front+ends"),
    Case("h-4x2-front-257", 4, 2, 106, "front", bay_length=2.57),
    Case("h-5x1-ends-157", 5, 1, 107, "front+ends", bay_length=1.57),
)
BAD = Case("bad-all-sheeting", 3, 2, 201, "front", all_sheeted=True, quick=True)


def _sheets(case: Case, model: ScaffoldModel) -> tuple[Sheeting, ...]:
    xs = sorted({round(float(x), 6) for b in model.bays for x in b.corners[:, 0]})
    if case.issue:
        b2, b3 = model.bay("B2"), model.bay("B3")
        return (Sheeting(x=(float(b2.corners[:, 0].min()), float(b3.corners[:, 0].max()))),)
    if case.all_sheeted:
        ys = [float(y) for b in model.bays for y in b.corners[:, 1]]
        return (
            Sheeting(x=(xs[0] - 0.3, xs[-1] + 0.3)),
            Sheeting(x=(0.0, max(ys) + 0.3), face="start"),
            Sheeting(x=(0.0, max(ys) + 0.3), face="end"),
        )
    return draw_sheeting(model, rng=case.seed)


def _stations(case: Case, site: Any) -> np.ndarray:
    front = default_stations(site, lift_station=False)
    if case.plan == "front":
        return front
    xs = [float(x) for b in site.model.bays for x in b.corners[:, 0]]
    ys = [float(y) for b in site.model.bays for y in b.corners[:, 1]]
    y = (min(ys) + max(ys)) / 2 + 1.0
    ends = np.array([[min(xs) - 4.0, y, 1.5], [max(xs) + 4.0, y, 1.5]])
    return np.concatenate([front, ends])


def _sheeted_truth_bays(model: ScaffoldModel, sheets: tuple[Sheeting, ...]) -> list[str]:
    """Truth bays whose outer face an opaque (open fraction < 0.2) sheet covers at least half."""
    out = []
    for b in model.bays:
        x0, x1 = float(b.corners[:, 0].min()), float(b.corners[:, 0].max())
        cover = 0.0
        for sh in sheets:
            if sh.face != "outer" or sh.open_fraction >= 0.2:
                continue
            cover += max(0.0, min(x1, sh.x[1]) - max(x0, sh.x[0]))
        if cover >= 0.5 * (x1 - x0):
            out.append(b.id)
    return out


def _match_bay(tb: Any, bays: Any) -> Any:
    for b in bays:
        d = np.abs(b.centre[:2] - tb.centre[:2])
        if d[0] <= 0.25 * tb.length and d[1] <= 0.2:
            return b
    return None


def _plane(outline: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A vertical rectangle's origin (3,), unit horizontal direction u and unit normal n."""
    p0 = np.asarray(outline[0], dtype=np.float64)
    d = np.asarray(outline[1], dtype=np.float64) - p0
    d[2] = 0.0
    u = d / max(float(np.linalg.norm(d)), 1e-12)
    return p0, u, np.array([-u[1], u[0], 0.0])


def _rect(outline: np.ndarray, p0: np.ndarray, u: np.ndarray) -> tuple[float, float, float, float]:
    """(s0, s1, z0, z1) of a vertical rectangle along u from p0."""
    s = (np.asarray(outline, dtype=np.float64) - p0) @ u
    z = np.asarray(outline, dtype=np.float64)[:, 2]
    return float(s.min()), float(s.max()), float(z.min()), float(z.max())


def _cells(r: tuple[float, float, float, float]) -> set[tuple[int, int]]:
    c = _SHEET_CELL
    i0, i1 = int(np.floor(r[0] / c)), int(np.ceil(r[1] / c))
    j0, j1 = int(np.floor(r[2] / c)), int(np.ceil(r[3] / c))
    return {(i, j) for i in range(i0, i1) for j in range(j0, j1)}


def score_sheets(
    records: list[dict[str, Any]], found: list[np.ndarray], xyz: np.ndarray
) -> dict[str, Any]:
    """The truth sheets' regions the scan shows, and which report sheets find them (see the
    module notes). ``records`` the truth's ``metadata["sheeting"]``, ``found`` the report
    sheets' corners (4, 3), ``xyz`` the scan, all in one frame."""
    outlines = [np.asarray(r["outline"], dtype=np.float64) for r in records]
    # regions: sheets in one plane touching edge to edge
    parent = list(range(len(outlines)))

    def root(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for i, j in itertools.combinations(range(len(outlines)), 2):
        p0, u, n = _plane(outlines[i])
        _, u2, _ = _plane(outlines[j])
        if abs(float(u @ u2)) < 0.99 or abs(float((outlines[j][0] - p0) @ n)) > 0.05:
            continue
        a, b = _rect(outlines[i], p0, u), _rect(outlines[j], p0, u)
        gap = max(a[0] - b[1], b[0] - a[1])
        if gap <= SHEET_TOUCH and min(a[3], b[3]) > max(a[2], b[2]):
            parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(len(outlines)):
        groups.setdefault(root(i), []).append(i)
    regions = []
    unseen = 0
    for members in groups.values():
        p0, u, n = _plane(outlines[members[0]])
        cells: set[tuple[int, int]] = set()
        seen: set[tuple[int, int]] = set()
        for i in members:
            r = _rect(outlines[i], p0, u)
            cells |= _cells(r)
            q = xyz - p0
            on = (
                (np.abs(q @ n) <= 0.03)
                & (q @ u >= r[0])
                & (q @ u <= r[1])
                & (xyz[:, 2] >= r[2])
                & (xyz[:, 2] <= r[3])
            )
            ij = np.floor(np.column_stack([q[on] @ u, xyz[on, 2]]) / _SHEET_CELL).astype(int)
            seen |= {(int(a), int(b)) for a, b in ij}
        seen &= cells
        if len(seen) * _SHEET_CELL**2 < SHEET_SEEN:
            unseen += 1
            continue
        regions.append((p0, u, n, cells, seen))
    pairs = []
    inside_any = [False] * len(found)
    for j, corners in enumerate(found):
        _, uf, _ = _plane(corners)
        for k, (p0, u, n, cells, seen) in enumerate(regions):
            centre = np.asarray(corners, dtype=np.float64).mean(axis=0)
            if abs(float(uf @ u)) < 0.95 or abs(float((centre - p0) @ n)) > 0.3:
                continue
            fc = _cells(_rect(corners, p0, u))
            inside = len(fc & cells) / max(len(fc), 1)
            cover = len(fc & seen) / max(len(seen), 1)
            if inside >= 0.5:
                inside_any[j] = True
                if cover >= 0.5:
                    pairs.append((cover, j, k))
    used_f: set[int] = set()
    used_r: set[int] = set()
    for _, j, k in sorted(pairs, reverse=True):
        if j not in used_f and k not in used_r:
            used_f.add(j)
            used_r.add(k)
    return {
        "sheets_truth": len(regions),
        "sheets_unseen": unseen,
        "sheets_found": len(found),
        "sheets_matched": len(used_r),
        "sheets_false": sum(1 for v in inside_any if not v),
    }


def run_case(case: Case) -> dict[str, Any]:
    t0 = time.perf_counter()
    model = generate_scaffold(
        n_bays=case.n_bays, n_lifts=case.n_lifts, bay_length=case.bay_length, rng=case.seed
    )
    sheets = _sheets(case, model)
    site = build_site(model, rng=case.seed, sheeting=sheets)
    heads = _stations(case, site)
    cloud = scan_tls(site, stations=heads, angular_resolution_deg=RESOLUTION_DEG, rng=case.seed)
    t1 = time.perf_counter()
    report = inspect(cloud, rng=0)
    t2 = time.perf_counter()
    truth = site.model
    status = {b["bay"]: b for b in report.extra["status"]["bays"]}
    placed_seen = CheckParams().placed_seen
    found = 0
    sheeted = _sheeted_truth_bays(truth, sheets)
    sheeted_ok = 0
    for tb in truth.bays:
        rb = _match_bay(tb, report.model.bays)
        if rb is None:
            continue
        found += 1
        if tb.id in sheeted:
            st = status[rb.id]["status"]
            seen = all(lf.coverage.get("frame", 0.0) >= placed_seen for lf in rb.lifts)
            if st == "not_observed" or (st == "safe" and seen and rb.lifts):
                sheeted_ok += 1
    critical = [f for f in report.findings if f.severity.value == "critical"]
    kinds = (ComponentKind.LEDGER, ComponentKind.GUARDRAIL, ComponentKind.TRANSOM)
    longest_true = max(c.shape.length for c in truth.of_kind(*kinds) if isinstance(c.shape, Tube))
    too_long = [
        round(c.shape.length, 2)
        for c in report.model.of_kind(*kinds)
        if isinstance(c.shape, Tube) and c.shape.length > longest_true + 0.05
    ]
    ev = evaluate(report.model, truth, truth_points=points_per_component(cloud, truth))
    tube = ev.scores["tube"]
    found_sheets = [
        np.asarray(c.shape.corners, dtype=np.float64)
        for c in report.model.of_kind(ComponentKind.SHEETING)
        if isinstance(c.shape, Board)
    ]
    sheet_score = score_sheets(truth.metadata.get("sheeting", []), found_sheets, cloud.xyz)
    sheets_found = len(found_sheets)
    rec: dict[str, Any] = {
        "case": case.name,
        "plan": case.plan,
        "n_bays_truth": len(truth.bays),
        "n_bays_report": len(report.model.bays),
        "bays_in_report": found,
        "sheeted": len(sheeted),
        "sheeted_ok": sheeted_ok,
        "false_critical": len(critical),
        "critical": [f"{f.defect} {f.bay} lift {f.lift}" for f in critical],
        "longest_true": round(longest_true, 3),
        "too_long": too_long,
        "tube_tp": tube.tp,
        "tube_fp": tube.fp,
        "tube_fn": tube.fn,
        "tube_f1": tube.f1,
        "sheets_drawn": len(sheets),
        **sheet_score,
        "summary": report.extra["status"]["summary"],
        "judged": report.extra["status"].get("judged"),
        "notes": report.extra.get("notes", []),
        "n_points": len(cloud),
        "scan_s": round(t1 - t0, 2),
        "inspect_s": round(t2 - t1, 2),
    }
    if case.all_sheeted:
        rec["bad_input_ok"] = (
            report.extra["status"]["summary"]["safe"] == 0
            and bool(rec["notes"])
            and sheets_found > 0
        )
    return rec


def pool(records: list[dict[str, Any]]) -> dict[str, Any]:
    tb = sum(r["n_bays_truth"] for r in records)
    sh = sum(r["sheeted"] for r in records)
    tp = sum(r["tube_tp"] for r in records)
    fp = sum(r["tube_fp"] for r in records)
    fn = sum(r["tube_fn"] for r in records)
    return {
        "cases": len(records),
        "bays_in_report": sum(r["bays_in_report"] for r in records) / tb if tb else None,
        "sheeted_ok": sum(r["sheeted_ok"] for r in records) / sh if sh else None,
        "sheeted_bays": sh,
        "false_critical": sum(r["false_critical"] for r in records),
        "too_long": sum(len(r["too_long"]) for r in records),
        "tube_f1": 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None,
        "sheets": sum(r["sheets_truth"] for r in records),
        "sheet_recall": (
            sum(r["sheets_matched"] for r in records) / sum(r["sheets_truth"] for r in records)
            if sum(r["sheets_truth"] for r in records)
            else None
        ),
        "sheets_false": sum(r["sheets_false"] for r in records),
    }


def _f(v: Any) -> str:
    return "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def markdown(groups: dict[str, dict[str, Any]], records: list[dict[str, Any]]) -> str:
    lines = [
        report_header(
            "Sheeting",
            (
                "Scaffolds with tarpaulins and debris netting on the outer face (edges at random, "
                "half on upright lines), TLS front-only and front+ends plans, inspected blind "
                f"with the `en` pack, {RESOLUTION_DEG} degrees. Targets: 100 % of bays in the "
                "report, every sheeted bay not observed or judged from points, 0 false critical "
                "findings, 0 members longer than the longest true member."
            ),
            command=command_line("bench_sheeting.py", sys.argv[1:]),
        ),
        "",
        "| set | cases | bays in report | sheeted bays ok | false critical | too long | tube F1 | "
        "sheet recall | false sheets |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in groups.items():
        lines.append(
            f"| {name} | {g['cases']} | {_f(g['bays_in_report'])} | {_f(g['sheeted_ok'])} "
            f"({g['sheeted_bays']}) | {g['false_critical']} | {g['too_long']} | "
            f"{_f(g['tube_f1'])} | {_f(g['sheet_recall'])} ({g['sheets']}) | "
            f"{g['sheets_false']} |"
        )
    lines += [
        "",
        "| case | plan | bays truth/report/found | sheeted ok | critical | too long | "
        "tube F1 | sheets seen/found/false (unseen) | inspect s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in records:
        lines.append(
            f"| {r['case']} | {r['plan']} | {r['n_bays_truth']}/{r['n_bays_report']}/"
            f"{r['bays_in_report']} | {r['sheeted_ok']}/{r['sheeted']} | "
            f"{', '.join(r['critical']) or 0} | {r['too_long'] or 0} | {_f(r['tube_f1'])} | "
            f"{r['sheets_truth']}/{r['sheets_matched']}/{r['sheets_false']} "
            f"({r['sheets_unseen']}) | {r['inspect_s']} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick subset only")
    ap.add_argument("--tuned", action="store_true", help="the tuned set only (for tuning)")
    ap.add_argument("--cases", help="comma-separated case names (default: all)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    sets = {"tuned": TUNED, "held_out": HELD_OUT, "bad_input": (BAD,)}
    if args.quick:
        sets = {k: tuple(c for c in v if c.quick) for k, v in sets.items()}
    if args.tuned:
        sets = {"tuned": sets["tuned"]}
    if args.cases:
        names = {n.strip() for n in args.cases.split(",")}
        sets = {k: tuple(c for c in v if c.name in names) for k, v in sets.items()}
    records: dict[str, list[dict[str, Any]]] = {}
    for name, cases in sets.items():
        records[name] = []
        for case in cases:
            rec = run_case(case)
            records[name].append(rec)
            print(
                f"{name:9} {case.name:24} bays {rec['bays_in_report']}/{rec['n_bays_truth']} "
                f"sheeted ok {rec['sheeted_ok']}/{rec['sheeted']} critical "
                f"{rec['false_critical']} too long {len(rec['too_long'])} "
                f"tube F1 {_f(rec['tube_f1'])} sheets {rec['sheets_matched']}/"
                f"{rec['sheets_truth']} false {rec['sheets_false']} ({rec['inspect_s']} s)",
                flush=True,
            )
    groups = {k: pool(v) for k, v in records.items() if k != "bad_input"}
    bad = records.get("bad_input", [])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "benchmark": "bench_sheeting",
        "quick": bool(args.quick),
        "src": src_state(),
        "pooled": groups,
        "bad_input_ok": all(r.get("bad_input_ok") for r in bad),
        "cases": records,
    }
    (out / "bench_sheeting.json").write_text(json.dumps(doc, indent=1, default=json_default))
    flat = [r for v in records.values() for r in v]
    (out / "bench_sheeting.md").write_text(markdown(groups, flat))
    h, t = groups.get("held_out", {}), groups.get("tuned", {})
    print(
        f"bench_sheeting: tuned bays {_f(t.get('bays_in_report'))} sheeted-ok "
        f"{_f(t.get('sheeted_ok'))} critical {t.get('false_critical')} too-long "
        f"{t.get('too_long')} F1 {_f(t.get('tube_f1'))} sheets {_f(t.get('sheet_recall'))} | "
        f"held-out bays "
        f"{_f(h.get('bays_in_report'))} sheeted-ok {_f(h.get('sheeted_ok'))} critical "
        f"{h.get('false_critical')} too-long {h.get('too_long')} F1 {_f(h.get('tube_f1'))} "
        f"sheets {_f(h.get('sheet_recall'))} | "
        f"bad input ok {doc['bad_input_ok']}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
