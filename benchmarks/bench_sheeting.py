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
- tube F1 over the observable truth (:func:`scaffscan.evaluate.evaluate`).

The first case is the issue's: a tarp over the two middle bays of a four-bay scaffold, edges on
the upright lines, scanned from the front only. ``TUNED`` cases are those the thresholds were set
on; ``HELD_OUT`` cases (other seeds and layouts) were never looked at while tuning; both are
reported apart. The bad-input case is a scan that is all sheeting (the scaffold behind an opaque
sheet on every face and the front, seen by no ray): the report must hold no ``safe`` bay, say
why in its notes and name the sheeting.

Run: ``python benchmarks/bench_sheeting.py`` (``--quick``: the issue's case, one tuned and one
held-out case, and the bad input). Writes ``results/bench_sheeting.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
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
from scaffscan.model import ComponentKind, ScaffoldModel, Tube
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
    sheets_found = len(report.model.of_kind(ComponentKind.SHEETING))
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
        "sheets_truth": len(sheets),
        "sheets_found": sheets_found,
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
        "| set | cases | bays in report | sheeted bays ok | false critical | too long | tube F1 |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in groups.items():
        lines.append(
            f"| {name} | {g['cases']} | {_f(g['bays_in_report'])} | {_f(g['sheeted_ok'])} "
            f"({g['sheeted_bays']}) | {g['false_critical']} | {g['too_long']} | "
            f"{_f(g['tube_f1'])} |"
        )
    lines += [
        "",
        "| case | plan | bays truth/report/found | sheeted ok | critical | too long | "
        "tube F1 | sheets truth/found | inspect s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in records:
        lines.append(
            f"| {r['case']} | {r['plan']} | {r['n_bays_truth']}/{r['n_bays_report']}/"
            f"{r['bays_in_report']} | {r['sheeted_ok']}/{r['sheeted']} | "
            f"{', '.join(r['critical']) or 0} | {r['too_long'] or 0} | {_f(r['tube_f1'])} | "
            f"{r['sheets_truth']}/{r['sheets_found']} | {r['inspect_s']} |"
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
                f"tube F1 {_f(rec['tube_f1'])} ({rec['inspect_s']} s)",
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
        f"{t.get('too_long')} F1 {_f(t.get('tube_f1'))} | held-out bays "
        f"{_f(h.get('bays_in_report'))} sheeted-ok {_f(h.get('sheeted_ok'))} critical "
        f"{h.get('false_critical')} too-long {h.get('too_long')} F1 {_f(h.get('tube_f1'))} | "
        f"bad input ok {doc['bad_input_ok']}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
