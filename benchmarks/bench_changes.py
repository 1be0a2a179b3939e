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

With ``--scans``, also pairs of inspected simulated scans of one scaffold (2 bays, 1 or 2
lifts; TLS at 0.15 degree steps with its stations, or a SLAM walk with none), each visit with
its own clutter, people and scan noise, the later one turned 40 degrees: unchanged, or with 2
components removed, 1 added and 2 moved by 6 to 30 cm (:func:`scaffscan.synth.alter_scaffold`)
before the later scan. Each pair is judged twice: with both scans' points (and the TLS
stations; see :mod:`scaffscan.changes._points`) and on the two reports alone. Scored: a true
change reported as itself, of its kind, within 0.5 m of it (``recall``), or as
``not_observed``; every other entry is false, ``not_observed`` ones counted apart (the scan
did not show the place: no claim either way). Tuned seeds 1, 2, 3, 8, 21, 22 (the pairs the
evidence was developed on); held-out 1001 to 1006, run once.

Run: ``python benchmarks/bench_changes.py [--quick] [--scans]``; ``--quick`` runs 6 pairs per
set (and the scan pairs of one seed per set).
"""

from __future__ import annotations

import argparse
import json
import os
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
SCAN_TUNED = (1, 2, 3, 8, 21, 22)
SCAN_HELD_OUT = (1001, 1002, 1003, 1004, 1005, 1006)
SCAN_CASES = (("tls", False), ("tls", True), ("slam", False), ("slam", True))
"""Each scan seed: a TLS pair unchanged and one changed; SLAM pairs likewise for the first
``SLAM_SEEDS`` seeds of each set (a SLAM inspection takes longer)."""
SLAM_SEEDS = 2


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


def _scan_site(
    model: Any, scanner: str, seed: int, yaw_deg: float, offset: tuple[float, float]
) -> tuple[Any, Any, Any]:
    """One visit: the site around ``model`` (its own clutter and people), scanned, placed by
    ``yaw_deg`` and ``offset``; the cloud, the stations (or ``None``) and the placement."""
    from scaffscan.synth import build_site, default_stations, placement, scan_slam, scan_tls

    g = np.random.default_rng(seed)
    site = build_site(model, rng=g)
    heads = None
    if scanner == "tls":
        heads = default_stations(site)
        cloud = scan_tls(site, stations=heads, angular_resolution_deg=0.15, rng=g)
    else:
        cloud = scan_slam(site, rng=g)
    T = placement(yaw_deg=yaw_deg, offset=(*offset, 0.0))
    return cloud.transformed(T), (None if heads is None else T.apply(heads)), T


def run_scans(seed: int, scanner: str, changed: bool) -> dict[str, Any]:
    """Two inspected scans of one scaffold (2 bays, 1 or 2 lifts), each visit with its own
    clutter, people and scan noise, the later one turned 40 degrees: unchanged, or with
    components removed (2), added (1) and moved (2, by 6 to 30 cm) between them. Scored in
    the later scan's frame: a true change found as itself, of its kind, within 0.5 m
    (``found``), or as ``not_observed`` (``hidden``); every other entry is false
    (``not_observed`` ones counted apart). Judged twice: with both scans' points (and the
    TLS stations), and on the two reports alone (``model_only``)."""
    from scaffscan import pipeline
    from scaffscan.synth import alter_scaffold

    g = np.random.default_rng(seed)
    old_m = generate_scaffold(n_bays=2, n_lifts=int(g.integers(1, 3)), rng=g)
    truth_pos: dict[str, list[tuple[Any, str]]] = {t: [] for t in ("removed", "added", "moved")}
    new_m = old_m
    if changed:
        alt = alter_scaffold(
            old_m, n_removed=2, n_added=1, n_moved=2, n_changed=0, yaw_deg=0.0, rng=g
        )
        new_m = alt.model.transformed(alt.transform.inverse())
        moved = {k for k, _ in alt.moved}
        for c in old_m.components:
            if c.id in alt.removed:
                truth_pos["removed"].append((c.centre, str(c.kind)))
        for c in new_m.components:
            if c.id in alt.added:
                truth_pos["added"].append((c.centre, str(c.kind)))
            if c.id in moved:
                truth_pos["moved"].append((c.centre, str(c.kind)))
    t0 = time.perf_counter()
    old_cloud, old_heads, _ = _scan_site(old_m, scanner, seed * 10 + 1, 0.0, (0.0, 0.0))
    new_cloud, new_heads, T_new = _scan_site(new_m, scanner, seed * 10 + 2, 40.0, (3.0, -2.0))
    ra, rb = pipeline.inspect(old_cloud), pipeline.inspect(new_cloud)
    t_inspect = time.perf_counter() - t0
    return _judge_pair(
        seed,
        scanner,
        changed,
        ra,
        rb,
        (old_cloud, old_heads),
        (new_cloud, new_heads),
        T_new,
        truth_pos,
        t_inspect,
        len(old_m.bays[0].lifts),
    )


def _judge_pair(
    seed: int,
    scanner: str,
    changed: bool,
    ra: Any,
    rb: Any,
    old: Any,
    new: Any,
    T_new: Any,
    truth_pos: dict[str, list[tuple[Any, str]]],
    t_inspect: float,
    n_lifts: int,
) -> dict[str, Any]:
    from scaffscan.changes import ScanPoints

    t0 = time.perf_counter()
    sa = ScanPoints.from_cloud(old[0], ra.model, stations=old[1])
    sb = ScanPoints.from_cloud(new[0], rb.model, stations=new[1])
    with_points = compare_reports(ra, rb, old_scan=sa, new_scan=sb)
    t_compare = time.perf_counter() - t0
    model_only = compare_reports(ra, rb)
    row: dict[str, Any] = {
        "seed": seed, "scanner": scanner, "changed": changed,
        "n_lifts": n_lifts, "inspect_s": round(t_inspect, 1),
        "compare_s": round(t_compare, 1),
        "truth": {t: len(v) for t, v in truth_pos.items()},
    }  # fmt: skip
    where = {
        t: [(T_new.apply(np.asarray(x)[None])[0], k) for x, k in v] for t, v in truth_pos.items()
    }
    for name, ch in (("points", with_points), ("model_only", model_only)):
        row[name] = _score_scan_pair(ch, where)
    return row


def _score_scan_pair(ch: Any, where: dict[str, list[tuple[Any, str]]]) -> dict[str, Any]:
    if not isinstance(ch, Changes):
        return {"aligned": False}
    used: set[int] = set()
    found = {t: 0 for t in where}
    hidden = 0
    for t, places in where.items():
        for at, kind in places:
            near = [
                k for k, c in enumerate(ch.changes)
                if c.change in (t, "not_observed") and k not in used and c.kind == kind
                and float(np.linalg.norm(c.location - at)) < 0.5
            ]  # fmt: skip
            if near:  # the change itself first, else a not_observed one
                k = min(near, key=lambda k: ch.changes[k].change != t)
                used.add(k)
                found[t] += ch.changes[k].change == t
                hidden += ch.changes[k].change == "not_observed"
    rest = [c for k, c in enumerate(ch.changes) if k not in used]
    false = [c for c in rest if c.change != "not_observed"]
    unseen = [c for c in rest if c.change == "not_observed"]
    return {
        "aligned": True,
        "found": found,
        "found_not_observed": hidden,
        "false": len(false),
        "false_list": [f"{c.change} {c.kind} {c.old_id or c.new_id}" for c in false],
        "not_observed": len(unseen),
        "not_observed_list": [f"{c.kind} {c.old_id or c.new_id}" for c in unseen],
        "n_confirmed": int(ch.evidence.get("n_confirmed", 0)),
        "n_unsupported": int(ch.evidence.get("n_unsupported", 0)),
    }


def summarise_scans(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"n_pairs": len(rows)}
    for name in ("points", "model_only"):
        ok = [r for r in rows if r[name]["aligned"]]
        out[f"{name}_aligned"] = len(ok)
        for t in ("removed", "added", "moved"):
            n = sum(r["truth"][t] for r in rows)
            k = sum(r[name]["found"][t] for r in ok)
            out[f"{name}_recall_{t}"] = f"{k}/{n}" + (f" ({k / n:.3f})" if n else "")
        out[f"{name}_found_not_observed"] = sum(r[name]["found_not_observed"] for r in ok)
        for scanner in ("tls", "slam"):
            for kind, flag in (("unchanged", False), ("changed", True)):
                sel = [r for r in ok if r["scanner"] == scanner and r["changed"] is flag]
                if sel:
                    key = f"{name}_{scanner}_{kind}"
                    out[f"{key}_false"] = sum(r[name]["false"] for r in sel)
                    out[f"{key}_not_observed"] = sum(r[name]["not_observed"] for r in sel)
    return out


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


def _finish(results: dict[str, Any], args: argparse.Namespace, t0: float) -> None:
    """Write the JSON and md results of the sets run so far and print the summary line."""
    results["wall_s"] = round(time.perf_counter() - t0, 1)
    results.setdefault("command", command_line("bench_changes.py", sys.argv[1:]))
    results["load_average"] = [round(v, 2) for v in os.getloadavg()]
    stem = "bench_changes_quick" if args.quick else "bench_changes"
    if args.only:
        stem = f"bench_changes_{args.only}"
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(results, indent=1, default=json_default))
    md = report_header(
        "Change detection benchmark",
        "Two inspections of one simulated scaffold, model level (see the module docstring of "
        "benchmarks/bench_changes.py): recall per change type and false changes.",
        command=command_line("bench_changes.py", sys.argv[1:]),
    )
    for part in results.get("parts", []):
        md += (
            f"- part `{part['file']}`: {part['command']}, commit {part['src']['commit'][:12]} "
            f"(digest {part['src']['digest']}), {part['wall_s']} s, load average at its end "
            f"{part['load_average']}\n"
        )
    if results.get("parts"):
        md += "\n"
    for name, s in results["sets"].items():
        md += f"## {name} seeds\n\n| measure | value |\n| --- | --- |\n"
        md += "".join(f"| {k} | {v} |\n" for k, v in s["summary"].items())
        if name.startswith("scans"):
            md += "\n| seed | scanner | lifts | truth | found (points) | false (points) "
            md += "| not_observed (points) | found (model only) | false (model only) "
            md += "| not_observed (model only) |\n"
            md += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
            for r in s["rows"]:
                cells = []
                for key in ("points", "model_only"):
                    e = r[key]
                    if not e["aligned"]:
                        cells += ["not aligned", "-", "-"]
                        continue
                    cells += [
                        str(e["found"]),
                        "; ".join(e["false_list"]) or "0",
                        "; ".join(e["not_observed_list"]) or "0",
                    ]
                md += (
                    f"| {r['seed']} | {r['scanner']} | {r['n_lifts']} | "
                    f"{r['truth'] if r['changed'] else 'unchanged'} | " + " | ".join(cells) + " |\n"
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
            for key in ("points", "model_only"):
                recall = ", ".join(f"{t} {m[f'{key}_recall_{t}']}" for t in TYPES[:3])
                false = ", ".join(
                    f"{k.removeprefix(key + '_').removesuffix('_false')} {v}"
                    for k, v in m.items()
                    if k.startswith(key) and k.endswith("_false")
                )
                parts.append(f"{name} [{key}]: recall {recall}; false {false}")
            continue
        recall = ", ".join(f"{t} {m[f'recall_{t}']}" for t in TYPES)
        parts.append(
            f"{name}: {m['n_aligned']}/{m['n_pairs']} aligned, recall {recall}, false "
            f"{m['false_changed_pairs']} (changed pairs) + {m['false_unchanged_pairs']} (unchanged)"
        )
    print("bench_changes: " + "; ".join(parts))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 pairs per seed set")
    ap.add_argument("--scans", action="store_true", help="also inspected simulated scan pairs")
    ap.add_argument(
        "--only", choices=("scans_held_out", "scans_tuned"), help="run this scan set alone"
    )
    ap.add_argument("--merge", nargs="+", metavar="JSON", help="join the sets of these results")
    args = ap.parse_args()
    sets = {"tuned": TUNED, "held_out": HELD_OUT}
    if args.quick:
        sets = {k: v[:6] for k, v in sets.items()}
    if args.only:
        sets, args.scans = {}, True
    results: dict[str, Any] = {"src": src_state(), "sets": {}}
    t0 = time.perf_counter()
    if args.merge:
        for path in args.merge:
            part = json.loads(Path(path).read_text())
            results["sets"].update(part["sets"])
            results.setdefault("parts", []).append(
                {"file": Path(path).name, "src": part["src"], "wall_s": part["wall_s"],
                 "load_average": part.get("load_average"),
                 "command": part.get("command", "-")}
            )  # fmt: skip
        args.scans = False
    for name, seeds in sets.items():
        rows = [run(s) for s in seeds]
        results["sets"][name] = {"rows": rows, "summary": summarise(rows)}
    _finish(results, args, t0)
    if args.scans:
        scan_sets = {"scans_held_out": SCAN_HELD_OUT, "scans_tuned": SCAN_TUNED}
        if args.only:
            scan_sets = {args.only: scan_sets[args.only]}
        for name, seeds in scan_sets.items():
            use = seeds[:1] if args.quick else seeds
            rows = []
            for k, seed in enumerate(use):
                for scanner, changed in SCAN_CASES:
                    if scanner == "slam" and k >= SLAM_SEEDS:
                        continue
                    rows.append(run_scans(seed, scanner, changed))
                    print(f"  {name} {seed} {scanner} changed={changed}", flush=True)
            results["sets"][name] = {"rows": rows, "summary": summarise_scans(rows)}
            _finish(results, args, t0)
    _finish(results, args, t0)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
