"""Plans benchmark: scaffolds of several runs (an L round a building's external corner, a U
round both, a closed plan round all four, a run with a free-standing tower beside it), each run
modelled in its own frame, and whether the report says what it did not model.

Each L case is :func:`scaffscan.pipeline.simulate` with ``plan="L"`` (a front run of N bays, a
side run of M bays at 90° sharing the corner standard, stations following the building round
and one on the top lift of each run); each U case ``plan="U"`` (a side run of M bays at each
end of the front), each O case ``plan="O"`` (a back run of N bays closing the U), each T case
``plan="T"`` (a run of N bays and a one-bay tower standing free 1.5 m past its end and 1 m
farther out, railed on all four sides, a station on its top deck too), each A case
``plan="A"`` (a side run of M bays at 30 to 60 degrees to the front round an obtuse corner,
sharing its first inner upright, stations beyond each run and on each top lift). Each is
inspected blind with the ``en`` pack and scored against the truth (figures pooled per plan):

- ``tube_f1`` and ``tubes_found`` (true tubes matched / observable true tubes), pooled, and the
  side run's (``run`` 2: a T plan's tower) true tubes missed;
- ``bays``: report bays / true bays;
- role accuracy (matched tube pairs whose roles agree), platform and toe-board F1, pooled;
- ``bays_found``: true bays with a report bay within ``BAY_MATCH`` of its centre in plan (every
  bay of every run), and the report's runs;
- ``corner_false``: findings of an open side (``missing_guardrail``, ``missing_toe_board``)
  within ``CORNER_REACH`` of a corner standard (an upright of two runs) in plan (the scene has
  no defect: each is false, an open end reported at a corner);
- ``unmodelled_reported``: the report holds the "outside every bay" note and its verdict is not
  ``safe`` whenever it has fewer bays than the truth (the part not modelled is said, never
  called safe); ``silent`` counts the cases where bays are missing and nothing is said.

Straight runs (``plan="straight"``, the same scanner resolution) are the control: their
``false_note`` counts reports that claim an unmodelled part where every true bay is in the
report (a note where the grid missed a bay is a true one).

``inspect_s_per_mpts``: inspection seconds per million points, per plan (the same machine and
run for every plan; on a loaded machine a ratio, not a speed).

``TUNED`` cases are those the unplaced-upright and run-splitting thresholds were looked at on;
``HELD_OUT`` cases (other seeds and sizes) were never looked at; both are reported apart.

Run: ``python benchmarks/bench_plans.py`` (``--quick``: one tuned, one held-out L and one
straight control; ``--jobs N``: cases in N processes). Writes ``results/bench_plans.json``
and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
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
NOTES = ("outside every bay", "no bay was modelled between")
"""The notes that say a part of the scaffold was not modelled (uprights no bay holds, a gap
between two bays)."""
BAY_MATCH = 0.3
"""A true bay is in the report where a report bay's centre lies this close in plan, metres."""
CORNER_REACH = 1.0
"""An open-side finding this close to the corner standard in plan is at the corner, metres."""
OPEN_SIDE = ("missing_guardrail", "missing_toe_board")


@dataclass(frozen=True)
class Case:
    name: str
    plan: str  # "L", "U", "O", "A", "T" or "straight"
    front: int
    side: int
    n_lifts: int
    seed: int
    bay_length: float = 2.07
    angle_deg: float = 45.0
    quick: bool = False


TUNED: tuple[Case, ...] = (
    Case("t-L-2+2x1", "L", 2, 2, 1, 1, quick=True),
    Case("t-L-3+2x2-issue", "L", 3, 2, 2, 2),
    Case("t-L-3+2x1", "L", 3, 2, 1, 2),
    Case("t-L-3+3x1", "L", 3, 3, 1, 3),
    Case("t-L-2+4x2", "L", 2, 4, 2, 4),
    Case("t-L-4+3x1-157", "L", 4, 3, 1, 6, bay_length=1.57),
    Case("t-U-4+2x1", "U", 4, 2, 1, 1),
    Case("t-O-3+2x1", "O", 3, 2, 1, 21),
    Case("t-O-4+2x1", "O", 4, 2, 1, 121),
    Case("t-A-3+2x1-45", "A", 3, 2, 1, 41),
    Case("t-A-2+3x1-30", "A", 2, 3, 1, 42, angle_deg=30.0),
    Case("t-T-3x1", "T", 3, 0, 1, 31),
    Case("t-T-2x2", "T", 2, 0, 2, 32),
    Case("t-straight-3x1", "straight", 3, 0, 1, 2),
    Case("t-straight-2x1", "straight", 2, 0, 1, 5),
)
HELD_OUT: tuple[Case, ...] = (
    Case("h-L-3+3x1", "L", 3, 3, 1, 101, quick=True),
    Case("h-L-4+2x2", "L", 4, 2, 2, 102),
    Case("h-L-2+3x1-257", "L", 2, 3, 1, 103, bay_length=2.57),
    Case("h-L-3+2x2-157", "L", 3, 2, 2, 104, bay_length=1.57),
    Case("h-U-5+2x1", "U", 5, 2, 1, 107),
    Case("h-O-4+3x1", "O", 4, 3, 1, 123),
    Case("h-A-3+2x1-60", "A", 3, 2, 1, 141, angle_deg=60.0),
    Case("h-A-4+2x2-40", "A", 4, 2, 2, 142, angle_deg=40.0),
    Case("h-T-4x1", "T", 4, 0, 1, 131),
    Case("h-T-3x2-157", "T", 3, 0, 2, 132, bay_length=1.57),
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
        side_angle_deg=case.angle_deg,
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
    notes = [n for n in report.extra.get("notes", []) if any(k in n for k in NOTES)]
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
        shared = {u for k, a in enumerate(ups) for b in ups[k + 1 :] for u in a & b}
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


PLANS = ("L", "U", "O", "A", "T", "straight")


def _plan_stats(rs: list[dict[str, Any]]) -> dict[str, Any]:
    """The pooled figures of one plan's cases."""

    def f1(key: str) -> float | None:
        tp, fp, fn = (sum(r[f"{key}_{k}"] for r in rs) for k in ("tp", "fp", "fn"))
        return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None

    def total(key: str) -> int:
        return sum(int(r[key]) for r in rs)

    pairs = total("role_pairs")
    points = total("n_points")
    return {
        "cases": len(rs),
        "tube_f1": f1("tube"),
        "tubes_found": total("tube_tp") / total("tube_truth") if total("tube_truth") else None,
        "role_accuracy": total("role_correct") / pairs if pairs else None,
        "platform_f1": f1("platform"),
        "toe_f1": f1("toe"),
        "bays_found": f"{total('bays_found')}/{total('n_bays_truth')}",
        "bays": f"{total('n_bays_report')}/{total('n_bays_truth')}",
        "corner_false": total("corner_false"),
        "side_missed": f"{total('side_missed')}/{total('side_tubes')}",
        "unmodelled_reported": f"{total('unmodelled_reported')}/{len(rs)}",
        "false_note": total("false_note"),
        "inspect_s_per_mpts": (sum(r["inspect_s"] for r in rs) / points * 1e6 if points else None),
    }


def pool(records: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {
        plan: _plan_stats([r for r in records if r["plan"] == plan])
        for plan in PLANS
        if any(r["plan"] == plan for r in records)
    }
    out["silent"] = sum(r["silent"] for r in records)
    return out


def _f(v: Any) -> str:
    return "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def markdown(
    groups: dict[str, dict[str, Any]],
    records: list[dict[str, Any]],
    *,
    load: tuple[float, float] | None = None,
) -> str:
    lines = [
        report_header(
            "Plans",
            (
                "Scaffolds of several runs: L plans round a building's external corner, U "
                "plans round both and closed (O) plans round all four (stations following the "
                "building round, one on the top lift "
                "of each run), two runs at 30-60 degrees round an obtuse corner (A), a run "
                "with a free-standing tower beside it (T: the run's "
                "stations and one on the tower's top deck), and straight controls, "
                "inspected blind with the `en` pack, "
                f"{RESOLUTION_DEG} degrees; each run detected in its own frame. Pooled per plan: "
                "tube F1, role accuracy, platform and toe-board F1, the true bays in the "
                "report, open-side findings at a corner (each false: no defect is injected), "
                "whether a part not modelled is reported (note + verdict not safe), and "
                "inspection seconds per million points."
            ),
            command=command_line("bench_plans.py", sys.argv[1:]),
        ),
        *(
            []
            if load is None
            else [
                f"Machine load (1-minute average) {load[0]} at the start, {load[1]} at the end: "
                "the seconds are a ratio between plans, not a speed."
            ]
        ),
        "",
        "| set | plan | cases | tube F1 | role accuracy | platform F1 | toe-board F1 "
        "| true bays in report | bays report/truth | corner open-side findings "
        "| side-run tubes missed | unmodelled reported | false note | inspect s per M points |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in groups.items():
        for plan in PLANS:
            if plan not in g:
                continue
            q = g[plan]
            lines.append(
                f"| {name} | {plan} | {q['cases']} | {_f(q['tube_f1'])} | "
                f"{_f(q['role_accuracy'])} | {_f(q['platform_f1'])} | {_f(q['toe_f1'])} | "
                f"{q['bays_found']} | {q['bays']} | {q['corner_false']} | {q['side_missed']} | "
                f"{q['unmodelled_reported']} | {q['false_note']} | "
                f"{_f(q['inspect_s_per_mpts'])} |"
            )
    silent = ", ".join(f"{k} {g['silent']}" for k, g in groups.items())
    lines += ["", f"Cases whose missing bays the report did not mention: {silent}."]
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
    ap.add_argument("--jobs", type=int, default=1, help="cases run in this many processes")
    args = ap.parse_args(argv)
    sets = {"tuned": TUNED, "held_out": HELD_OUT}
    if args.quick:
        sets = {k: tuple(c for c in v if c.quick) for k, v in sets.items()}
    if args.tuned:
        sets = {"tuned": sets["tuned"]}
    load_start = os.getloadavg()[0]
    flat_cases = [(name, case) for name, cases in sets.items() for case in cases]
    done: dict[int, dict[str, Any]] = {}

    def show(i: int) -> None:
        name, case = flat_cases[i]
        rec = done[i]
        print(
            f"{name:9} {case.name:20} bays {rec['n_bays_report']}/{rec['n_bays_truth']} "
            f"tube F1 {_f(rec['tube_f1'])} side missed {rec['side_missed']}/"
            f"{rec['side_tubes']} verdict {rec['verdict']} note {rec['note'] is not None} "
            f"({rec['inspect_s']} s)",
            flush=True,
        )

    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as workers:
            futures = {workers.submit(run_case, c): i for i, (_, c) in enumerate(flat_cases)}
            for fut in as_completed(futures):
                done[futures[fut]] = fut.result()
                show(futures[fut])
    else:
        for i, (_, case) in enumerate(flat_cases):
            done[i] = run_case(case)
            show(i)
    records: dict[str, list[dict[str, Any]]] = {name: [] for name in sets}
    for i, (name, _) in enumerate(flat_cases):
        records[name].append(done[i])
    groups = {k: pool(v) for k, v in records.items()}
    load = (round(load_start, 1), round(os.getloadavg()[0], 1))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_plans_quick" if args.quick else "bench_plans"
    doc = {
        "benchmark": "bench_plans",
        "quick": bool(args.quick),
        "resolution_deg": RESOLUTION_DEG,
        "load_1min": {"start": load[0], "end": load[1]},
        "src": src_state(),
        "pooled": groups,
        "cases": records,
    }
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=json_default))
    flat = [r for v in records.values() for r in v]
    (out / f"{stem}.md").write_text(markdown(groups, flat, load=load))
    for name, g in groups.items():
        for plan in PLANS:
            if plan in g:
                q = g[plan]
                print(
                    f"bench_plans: {name} {plan}: tube F1 {_f(q['tube_f1'])} role "
                    f"{_f(q['role_accuracy'])} platform {_f(q['platform_f1'])} toe "
                    f"{_f(q['toe_f1'])} bays {q['bays_found']} corner {q['corner_false']} "
                    f"false note {q['false_note']} s/Mpts {_f(q['inspect_s_per_mpts'])}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
