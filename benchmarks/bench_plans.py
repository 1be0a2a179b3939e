"""Plans benchmark: L-shaped scaffolds round an external corner, and whether the report says
what it did not model.

Each L case is :func:`scaffscan.pipeline.simulate` with ``plan="L"`` (a front run of N bays, a
side run of M bays at 90° sharing the corner standard, stations following the building round
and one on the top lift of each run), inspected blind with the ``en`` pack and scored against
the truth:

- ``tube_f1`` and ``tubes_found`` (true tubes matched / observable true tubes), pooled, and the
  side run's (``run`` 2) true tubes missed;
- ``bays``: report bays / true bays;
- role accuracy (matched tube pairs whose roles agree), platform and toe-board F1, pooled;
- ``bays_found``: true bays with a report bay within ``BAY_MATCH`` of its centre in plan (every
  bay of every run), and the report's runs;
- ``corner_false``: findings of an open side (``missing_guardrail``, ``missing_toe_board``)
  within ``CORNER_REACH`` of the corner standard in plan (the scene has no defect: each is
  false, an open end reported at a corner);
- ``unmodelled_reported``: the report holds the "outside every bay" note and its verdict is not
  ``safe`` whenever it has fewer bays than the truth (the part not modelled is said, never
  called safe); ``silent`` counts the cases where bays are missing and nothing is said.

Straight runs (``plan="straight"``, the same scanner resolution) are the control: their
``false_note`` counts reports that claim an unmodelled part where every true bay is in the
report (a note where the grid missed a bay is a true one).

``TUNED`` cases are those the unplaced-upright thresholds were looked at on; ``HELD_OUT`` cases
(other seeds and sizes) were never looked at; both are reported apart.

Run: ``python benchmarks/bench_plans.py`` (``--quick``: one tuned, one held-out L and one
straight control). Writes ``results/bench_plans.json`` and ``.md``.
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
from scaffscan.model import TUBE_KINDS
from scaffscan.pipeline import inspect, simulate
from scaffscan.report import verdict

RESULTS = Path(__file__).resolve().parent / "results"
RESOLUTION_DEG = 0.25
NOTE = "outside every bay"
BAY_MATCH = 0.3
"""A true bay is in the report where a report bay's centre lies this close in plan, metres."""
CORNER_REACH = 1.0
"""An open-side finding this close to the corner standard in plan is at the corner, metres."""
OPEN_SIDE = ("missing_guardrail", "missing_toe_board")


@dataclass(frozen=True)
class Case:
    name: str
    plan: str  # "L" or "straight"
    front: int
    side: int
    n_lifts: int
    seed: int
    bay_length: float = 2.07
    quick: bool = False


TUNED: tuple[Case, ...] = (
    Case("t-L-2+2x1", "L", 2, 2, 1, 1, quick=True),
    Case("t-L-3+2x2-issue", "L", 3, 2, 2, 2),
    Case("t-L-3+2x1", "L", 3, 2, 1, 2),
    Case("t-L-3+3x1", "L", 3, 3, 1, 3),
    Case("t-L-2+4x2", "L", 2, 4, 2, 4),
    Case("t-L-4+3x1-157", "L", 4, 3, 1, 6, bay_length=1.57),
    Case("t-straight-3x1", "straight", 3, 0, 1, 2),
    Case("t-straight-2x1", "straight", 2, 0, 1, 5),
)
HELD_OUT: tuple[Case, ...] = (
    Case("h-L-3+3x1", "L", 3, 3, 1, 101, quick=True),
    Case("h-L-4+2x2", "L", 4, 2, 2, 102),
    Case("h-L-2+3x1-257", "L", 2, 3, 1, 103, bay_length=2.57),
    Case("h-L-3+2x2-157", "L", 3, 2, 2, 104, bay_length=1.57),
    Case("h-straight-4x2", "straight", 4, 0, 2, 105, quick=True),
    Case("h-straight-3x1-257", "straight", 3, 0, 1, 106, bay_length=2.57),
)


def run_case(case: Case) -> dict[str, Any]:
    t0 = time.perf_counter()
    scan = simulate(
        n_bays=case.front,
        side_bays=max(case.side, 1),
        n_lifts=case.n_lifts,
        bay_length=case.bay_length,
        plan=case.plan,
        clutter=True,
        resolution_deg=RESOLUTION_DEG,
        rng=case.seed,
    )
    t1 = time.perf_counter()
    report = inspect(scan.cloud, stations=scan.truth.metadata["stations"])
    t2 = time.perf_counter()
    truth = scan.truth
    ev = evaluate(report.model, truth, truth_points=points_per_component(scan.cloud, truth))
    tube = ev.scores["tube"]
    unmatched = set(ev.matching.unmatched_truth)
    unobservable = set(ev.unobservable)
    side_tubes = [
        c.id
        for c in truth.components
        if c.kind in TUBE_KINDS and c.attrs.get("run") == 2 and c.id not in unobservable
    ]
    side_missed = sum(1 for i in side_tubes if i in unmatched)
    notes = [n for n in report.extra.get("notes", []) if NOTE in n]
    plat, toe = ev.scores["platform"], ev.scores["toe_board"]
    centres = np.array([b.centre[:2] for b in report.model.bays]).reshape(-1, 2)
    bays_found = sum(
        1
        for b in truth.bays
        if len(centres) and np.linalg.norm(centres - b.centre[:2], axis=1).min() < BAY_MATCH
    )
    corner_false = 0
    runs = truth.metadata.get("runs")
    if runs:
        ups = [{u for b in truth.bays if b.id in ids for u in b.uprights} for ids in runs.values()]
        shared = set.intersection(*ups) if len(ups) > 1 else set()
        at = [truth[u].centre[:2] for u in shared if u in truth]
        corner_false = sum(
            1
            for f in report.findings
            if f.defect in OPEN_SIDE
            and any(np.linalg.norm(f.location[:2] - q) < CORNER_REACH for q in at)
        )
    word = verdict(report).verdict
    short = len(report.model.bays) < len(truth.bays)
    return {
        "case": case.name,
        "plan": case.plan,
        "n_bays_truth": len(truth.bays),
        "n_bays_report": len(report.model.bays),
        "tube_tp": tube.tp,
        "tube_fp": tube.fp,
        "tube_fn": tube.fn,
        "tube_truth": tube.truth,
        "tube_f1": tube.f1,
        "role_pairs": ev.role_pairs,
        "role_correct": ev.role_correct,
        "platform_tp": plat.tp,
        "platform_fp": plat.fp,
        "platform_fn": plat.fn,
        "toe_tp": toe.tp,
        "toe_fp": toe.fp,
        "toe_fn": toe.fn,
        "bays_found": bays_found,
        "report_runs": len(report.model.metadata.get("runs", {})) or 1,
        "corner_false": corner_false,
        "findings": sorted(f.defect for f in report.findings),
        "side_tubes": len(side_tubes),
        "side_missed": side_missed,
        "note": notes[0] if notes else None,
        "verdict": word,
        "unmodelled_reported": bool(notes) and word != "safe",
        "silent": short and not notes,
        "false_note": bool(notes) and not short and case.plan == "straight",
        "n_points": len(scan.cloud),
        "scan_s": round(t1 - t0, 2),
        "inspect_s": round(t2 - t1, 2),
    }


def pool(records: list[dict[str, Any]]) -> dict[str, Any]:
    ls = [r for r in records if r["plan"] == "L"]
    st = [r for r in records if r["plan"] == "straight"]

    def f1(rs: list[dict[str, Any]], key: str = "tube") -> float | None:
        tp, fp, fn = (sum(r[f"{key}_{k}"] for r in rs) for k in ("tp", "fp", "fn"))
        return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None

    def role(rs: list[dict[str, Any]]) -> float | None:
        n = sum(r["role_pairs"] for r in rs)
        return sum(r["role_correct"] for r in rs) / n if n else None

    truth = sum(r["tube_truth"] for r in ls)
    return {
        "l_cases": len(ls),
        "l_tube_f1": f1(ls),
        "l_tubes_found": sum(r["tube_tp"] for r in ls) / truth if truth else None,
        "l_side_missed": f"{sum(r['side_missed'] for r in ls)}/{sum(r['side_tubes'] for r in ls)}",
        "l_bays": f"{sum(r['n_bays_report'] for r in ls)}/{sum(r['n_bays_truth'] for r in ls)}",
        "l_bays_found": f"{sum(r['bays_found'] for r in ls)}/{sum(r['n_bays_truth'] for r in ls)}",
        "l_role_accuracy": role(ls),
        "l_platform_f1": f1(ls, "platform"),
        "l_toe_f1": f1(ls, "toe"),
        "l_corner_false": sum(r["corner_false"] for r in ls),
        "l_unmodelled_reported": f"{sum(r['unmodelled_reported'] for r in ls)}/{len(ls)}",
        "silent": sum(r["silent"] for r in records),
        "straight_cases": len(st),
        "straight_tube_f1": f1(st),
        "straight_role_accuracy": role(st),
        "straight_platform_f1": f1(st, "platform"),
        "straight_toe_f1": f1(st, "toe"),
        "straight_false_note": sum(r["false_note"] for r in st),
    }


def _f(v: Any) -> str:
    return "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def markdown(groups: dict[str, dict[str, Any]], records: list[dict[str, Any]]) -> str:
    lines = [
        report_header(
            "Plans",
            (
                "L-shaped scaffolds round an external corner (stations following the building "
                "round, one on the top lift of each run) and straight controls, inspected blind "
                f"with the `en` pack, {RESOLUTION_DEG} degrees. What is measured: whether the "
                "part not modelled is reported (note + verdict not safe), never silently "
                "dropped; tube F1 and bays show how much is still not modelled."
            ),
            command=command_line("bench_plans.py", sys.argv[1:]),
        ),
        "",
        "| set | L cases | L tube F1 | L role accuracy | L platform F1 | L toe-board F1 "
        "| L true bays in report | L bays report/truth | corner open-side findings "
        "| side-run tubes missed | unmodelled reported | silent |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in groups.items():
        lines.append(
            f"| {name} | {g['l_cases']} | {_f(g['l_tube_f1'])} | {_f(g['l_role_accuracy'])} | "
            f"{_f(g['l_platform_f1'])} | {_f(g['l_toe_f1'])} | {g['l_bays_found']} | "
            f"{g['l_bays']} | {g['l_corner_false']} | {g['l_side_missed']} | "
            f"{g['l_unmodelled_reported']} | {g['silent']} |"
        )
    lines += [
        "",
        "| set | straight cases | straight tube F1 | role accuracy | platform F1 | toe-board F1 "
        "| false note |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in groups.items():
        lines.append(
            f"| {name} | {g['straight_cases']} | {_f(g['straight_tube_f1'])} | "
            f"{_f(g['straight_role_accuracy'])} | {_f(g['straight_platform_f1'])} | "
            f"{_f(g['straight_toe_f1'])} | {g['straight_false_note']} |"
        )
    lines += [
        "",
        "| case | runs | bays report/truth | true bays in report | tube F1 | side missed "
        "| corner open-side | findings | verdict | note | points | inspect s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in records:
        note = "-" if r["note"] is None else r["note"].split(": ", 1)[-1][:90] + "…"
        found = ", ".join(f"{d} {r['findings'].count(d)}" for d in sorted(set(r["findings"])))
        lines.append(
            f"| {r['case']} | {r['report_runs']} | {r['n_bays_report']}/{r['n_bays_truth']} | "
            f"{r['bays_found']}/{r['n_bays_truth']} | {_f(r['tube_f1'])} | "
            f"{r['side_missed']}/{r['side_tubes']} | {r['corner_false']} | {found or '-'} | "
            f"{r['verdict']} | {note} | {r['n_points']} | {r['inspect_s']} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick subset only")
    ap.add_argument("--tuned", action="store_true", help="the tuned set only (for tuning)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    sets = {"tuned": TUNED, "held_out": HELD_OUT}
    if args.quick:
        sets = {k: tuple(c for c in v if c.quick) for k, v in sets.items()}
    if args.tuned:
        sets = {"tuned": sets["tuned"]}
    records: dict[str, list[dict[str, Any]]] = {}
    for name, cases in sets.items():
        records[name] = []
        for case in cases:
            rec = run_case(case)
            records[name].append(rec)
            print(
                f"{name:9} {case.name:20} bays {rec['n_bays_report']}/{rec['n_bays_truth']} "
                f"tube F1 {_f(rec['tube_f1'])} side missed {rec['side_missed']}/"
                f"{rec['side_tubes']} verdict {rec['verdict']} note {rec['note'] is not None} "
                f"({rec['inspect_s']} s)",
                flush=True,
            )
    groups = {k: pool(v) for k, v in records.items()}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_plans_quick" if args.quick else "bench_plans"
    doc = {
        "benchmark": "bench_plans",
        "quick": bool(args.quick),
        "resolution_deg": RESOLUTION_DEG,
        "src": src_state(),
        "pooled": groups,
        "cases": records,
    }
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=json_default))
    flat = [r for v in records.values() for r in v]
    (out / f"{stem}.md").write_text(markdown(groups, flat))
    t, h = groups.get("tuned", {}), groups.get("held_out", {})
    print(
        f"bench_plans: tuned L F1 {_f(t.get('l_tube_f1'))} role {_f(t.get('l_role_accuracy'))} "
        f"platform {_f(t.get('l_platform_f1'))} toe {_f(t.get('l_toe_f1'))} corner "
        f"{t.get('l_corner_false')} bays {t.get('l_bays')} unmodelled "
        f"reported {t.get('l_unmodelled_reported')} silent {t.get('silent')} false note "
        f"{t.get('straight_false_note')} | held-out L F1 {_f(h.get('l_tube_f1'))} role "
        f"{_f(h.get('l_role_accuracy'))} platform {_f(h.get('l_platform_f1'))} toe "
        f"{_f(h.get('l_toe_f1'))} corner {h.get('l_corner_false')} bays "
        f"{h.get('l_bays')} unmodelled reported {h.get('l_unmodelled_reported')} silent "
        f"{h.get('silent')} false note {h.get('straight_false_note')}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
