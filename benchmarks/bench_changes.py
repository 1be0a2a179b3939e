"""Change detection between two inspections: recall per change type and false changes.

Each pair is one simulated scaffold (3 to 8 bays, 1 to 4 lifts, bay lengths, stair or not and
braces varied) and its later inspection (:func:`scaffscan.synth.alter_scaffold`: 0 to 4
components each removed, added, moved by 6 to 30 cm and changed in diameter, the whole turned
and shifted into another scan's frame), both scattered by a few mm as two detections of one
component differ (:func:`scaffscan.synth.jitter_model`, sigma 2 to 5 mm). Half the pairs
change nothing. Scored: for each change type, the true changes found (``recall``); every
change reported that is not a true one (``false``), on changed and on unchanged pairs.

The *tuned* seeds (1...) are those the tolerances were chosen on; the *held-out* seeds (1001...)
were never looked at while tuning. Model level (no point clouds): what is measured is the
alignment, the pairing and the evidence, not the detector (see docs/changes.md).

With ``--scans``, also two simulated scans of one scaffold, each inspected (the detector's
own scatter between scans included): the later one turned 40 degrees and either unchanged but
scanned with another noise level, or with a defect injected (rails, a toe-board or a deck taken
off). Scored there: the truly removed components found ``removed`` (or ``not_observed``), of
their kind and within 0.5 m (a deck or toe-board seen in part has its centre off the truth's),
and every other change reported (``false``). Tuned seed 8; held-out 21 and 22.

Run: ``python benchmarks/bench_changes.py [--quick] [--scans]``; ``--quick`` runs 6 pairs per
set (and one scan pair per set).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from _provenance import command_line, json_default, report_header, src_state
from scaffscan.changes import COMPONENT_CHANGES, Changes, compare_reports
from scaffscan.geometry import RigidTransform
from scaffscan.model import Report
from scaffscan.synth import alter_scaffold, generate_scaffold, jitter_model

TUNED = tuple(range(1, 41))
HELD_OUT = tuple(range(1001, 1041))
TYPES = ("removed", "added", "moved", "changed")
SCAN_TUNED = (8,)
SCAN_HELD_OUT = (21, 22)
SCAN_CASES = ((), ("missing_guardrail",), ("missing_toe_board",), ("missing_platform",))
"""The later scan's defects: none (an unchanged scaffold), then one removal each."""


def run(seed: int) -> dict[str, Any]:
    g = np.random.default_rng(seed)
    n_bays, n_lifts = int(g.integers(3, 9)), int(g.integers(1, 5))
    lengths = [float(g.choice([1.57, 2.07, 2.57, 3.07])) for _ in range(n_bays)]
    m = generate_scaffold(
        n_bays=n_bays, n_lifts=n_lifts, bay_length=lengths, stair=bool(g.random() < 0.7),
        braces=sorted({int(b) for b in g.integers(1, n_bays + 1, size=max(1, n_bays // 3))}),
        rng=g,
    )  # fmt: skip
    sigma = float(g.uniform(0.002, 0.005))
    unchanged = bool(seed % 2 == 0)
    if unchanged:
        T = RigidTransform.from_yaw_deg(
            float(g.uniform(-180, 180)), translation=[*g.uniform(-5, 5, 2), 0.0]
        )
        new_model, truth = m.transformed(T), {t: set() for t in TYPES}
    else:
        counts = {t: int(g.integers(0, 5)) for t in TYPES}
        counts["removed"] = max(counts["removed"], 1)
        alt = alter_scaffold(
            m, n_removed=counts["removed"], n_added=counts["added"], n_moved=counts["moved"],
            n_changed=counts["changed"], rng=g,
        )  # fmt: skip
        new_model = alt.model
        truth = {
            "removed": set(alt.removed),
            "added": set(alt.added),
            "moved": {k for k, _ in alt.moved},
            "changed": set(alt.changed),
        }
    old = jitter_model(m, sigma=sigma, rng=g)
    new = jitter_model(new_model, sigma=sigma, rng=g)
    t0 = time.perf_counter()
    ch = compare_reports(Report(old), Report(new))
    secs = time.perf_counter() - t0
    row: dict[str, Any] = {
        "seed": seed, "n_bays": n_bays, "n_lifts": n_lifts, "n_components": len(m),
        "sigma": round(sigma, 4), "unchanged": unchanged, "seconds": round(secs, 3),
    }  # fmt: skip
    if not isinstance(ch, Changes):
        row["aligned"] = False
        row["truth"] = {t: len(v) for t, v in truth.items()}
        return row
    got: dict[str, set[str]] = defaultdict(set)
    for c in ch.changes:
        got[c.change].add(str(c.old_id or c.new_id))
    row["aligned"] = True
    row["truth"] = {t: len(truth[t]) for t in TYPES}
    row["found"] = {t: len(truth[t] & got[t]) for t in TYPES}
    row["false"] = sum(len(got[t] - truth.get(t, set())) for t in COMPONENT_CHANGES)
    row["false_changes"] = {t: sorted(got[t] - truth.get(t, set())) for t in COMPONENT_CHANGES}
    return row


def run_scans(seed: int, defects: tuple[str, ...]) -> dict[str, Any]:
    """Two inspected scans of one scaffold (2 bays x 1 lift, 0.15 degree steps)."""
    from scaffscan import pipeline

    kw: dict[str, Any] = {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.15, "rng": seed}
    a = pipeline.simulate(**kw)
    b = pipeline.simulate(**kw, yaw_deg=40.0, defects=defects, noise=None if defects else 0.003)
    t0 = time.perf_counter()
    ra, rb = pipeline.inspect(a.cloud), pipeline.inspect(b.cloud)
    t_inspect = time.perf_counter() - t0
    ch = compare_reports(ra, rb)
    row: dict[str, Any] = {"seed": seed, "defects": list(defects), "inspect_s": round(t_inspect, 1)}
    gone = {c.id for c in a.truth.components} - {c.id for c in b.truth.components}
    row["truth_removed"] = len(gone)
    if not isinstance(ch, Changes):
        row["aligned"] = False
        return row
    T = np.asarray(ch.alignment["transform"])
    where = [((T @ [*a.truth[c].centre, 1.0])[:3], str(a.truth[c].kind)) for c in sorted(gone)]
    used: set[int] = set()
    found = hidden = 0
    for at, kind in where:
        near = [
            k for k, c in enumerate(ch.changes)
            if c.change in ("removed", "not_observed") and k not in used
            and c.kind == kind and float(np.linalg.norm(c.location - at)) < 0.5
        ]  # fmt: skip
        if near:
            used.add(near[0])
            found += ch.changes[near[0]].change == "removed"
            hidden += ch.changes[near[0]].change == "not_observed"
    false = [c for k, c in enumerate(ch.changes) if k not in used]
    row.update(aligned=True, found=found, found_not_observed=hidden, n_changes=len(ch.changes))
    row["false"] = len(false)
    row["false_by_change"] = {t: sum(c.change == t for c in false) for t in COMPONENT_CHANGES}
    row["false_list"] = [f"{c.change} {c.kind} {c.old_id or c.new_id}" for c in false]
    return row


def summarise_scans(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r["aligned"]]
    n = sum(r["truth_removed"] for r in rows)
    k = sum(r["found"] for r in ok)
    return {
        "n_pairs": len(rows),
        "n_aligned": len(ok),
        "recall_removed": f"{k}/{n}",
        "found_not_observed": sum(r["found_not_observed"] for r in ok),
        "false_changed_pairs": sum(r["false"] for r in ok if r["defects"]),
        "false_unchanged_pairs": sum(r["false"] for r in ok if not r["defects"]),
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    aligned = [r for r in rows if r["aligned"]]
    out: dict[str, Any] = {"n_pairs": len(rows), "n_aligned": len(aligned)}
    for t in TYPES:
        n = sum(r["truth"][t] for r in rows)
        k = sum(r["found"][t] for r in aligned)
        out[f"recall_{t}"] = f"{k}/{n}" + (f" ({k / n:.3f})" if n else "")
    out["false_changed_pairs"] = sum(r["false"] for r in aligned if not r["unchanged"])
    out["false_unchanged_pairs"] = sum(r["false"] for r in aligned if r["unchanged"])
    out["median_seconds"] = round(float(np.median([r["seconds"] for r in rows])), 3)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 pairs per seed set")
    ap.add_argument("--scans", action="store_true", help="also inspected simulated scan pairs")
    args = ap.parse_args()
    sets = {"tuned": TUNED, "held_out": HELD_OUT}
    if args.quick:
        sets = {k: v[:6] for k, v in sets.items()}
    results: dict[str, Any] = {"src": src_state(), "sets": {}}
    t0 = time.perf_counter()
    for name, seeds in sets.items():
        rows = [run(s) for s in seeds]
        results["sets"][name] = {"rows": rows, "summary": summarise(rows)}
    if args.scans:
        scan_sets = {"scans_tuned": SCAN_TUNED, "scans_held_out": SCAN_HELD_OUT}
        cases = SCAN_CASES[:2] if args.quick else SCAN_CASES
        for name, seeds in scan_sets.items():
            use = seeds[:1] if args.quick else seeds
            rows = [run_scans(s, d) for s in use for d in cases]
            results["sets"][name] = {"rows": rows, "summary": summarise_scans(rows)}
    results["wall_s"] = round(time.perf_counter() - t0, 1)
    stem = "bench_changes_quick" if args.quick else "bench_changes"
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(results, indent=1, default=json_default))
    md = report_header(
        "Change detection benchmark",
        "Two inspections of one simulated scaffold, model level (see the module docstring of "
        "benchmarks/bench_changes.py): recall per change type and false changes.",
        command=command_line("bench_changes.py", sys.argv[1:]),
    )
    for name, s in results["sets"].items():
        md += f"## {name} seeds\n\n| measure | value |\n| --- | --- |\n"
        md += "".join(f"| {k} | {v} |\n" for k, v in s["summary"].items())
        if name.startswith("scans"):
            md += "\n| seed | later defects | truly removed | found removed | found not_observed "
            md += "| false changes |\n| --- | --- | --- | --- | --- | --- |\n"
            for r in s["rows"]:
                md += (
                    f"| {r['seed']} | {', '.join(r['defects']) or 'none'} | {r['truth_removed']} "
                    f"| {r.get('found', '-')} | {r.get('found_not_observed', '-')} | "
                    f"{'; '.join(r.get('false_list', [])) or 0} |\n"
                )
            md += "\n"
            continue
        md += "\n| seed | bays x lifts | components | unchanged | truth | found | false |\n"
        md += "| --- | --- | --- | --- | --- | --- | --- |\n"
        for r in s["rows"]:
            md += (
                f"| {r['seed']} | {r['n_bays']} x {r['n_lifts']} | {r['n_components']} | "
                f"{r['unchanged']} | {r['truth']} | {r.get('found', 'not aligned')} | "
                f"{r.get('false', '-')} |\n"
            )
        md += "\n"
    (out / f"{stem}.md").write_text(md)
    parts = []
    for name, s in results["sets"].items():
        m = s["summary"]
        if name.startswith("scans"):
            parts.append(
                f"{name}: {m['n_aligned']}/{m['n_pairs']} aligned, removed {m['recall_removed']} "
                f"(+{m['found_not_observed']} not_observed), false {m['false_changed_pairs']} "
                f"(changed pairs) + {m['false_unchanged_pairs']} (unchanged)"
            )
            continue
        recall = ", ".join(f"{t} {m[f'recall_{t}']}" for t in TYPES)
        parts.append(
            f"{name}: {m['n_aligned']}/{m['n_pairs']} aligned, recall {recall}, false "
            f"{m['false_changed_pairs']} (changed pairs) + {m['false_unchanged_pairs']} (unchanged)"
        )
    print("bench_changes: " + "; ".join(parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
