"""Benchmark: clean scaffolds scanned coarsely, where the bay grid may miss an upright.

Each case simulates a clean scaffold (2 to 4 bays, 1 or 2 lifts, no defect injected) with the
default terrestrial stations at a coarse angular step (0.2 to 0.3 degrees: 3.5 to 5 cm between
points at 10 m, where a 48 mm tube gets one or two points per scan line), inspects it blind with
the ``en`` pack and counts:

- **false critical findings**: every critical finding is false (the scaffold is clean);
- **false missing or oversized**: ``missing_*`` and ``oversized_bay`` findings;
- the cases whose report shows uprights outside every bay (``unmodelled_uprights``) and whose
  verdict is ``safe`` while the truth's bays are not all in the report (never allowed).

The *tuned* seeds (1 to 8) are those the rules' handling of unmodelled uprights was looked at
on; the *held-out* seeds (1001 to 1008) are run once.

Writes ``benchmarks/results/bench_sparse.json`` and ``.md`` and prints a summary line.

    python benchmarks/bench_sparse.py [--seeds tuned|held-out|both]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state

RESULTS = Path(__file__).resolve().parent / "results"
TUNED = tuple(range(1, 9))
HELD_OUT = tuple(range(1001, 1009))


def run_case(seed: int) -> dict[str, Any]:
    from scaffscan import pipeline
    from scaffscan.report import verdict

    g = np.random.default_rng(seed)
    n_bays, n_lifts = int(g.integers(2, 5)), int(g.integers(1, 3))
    step = float(np.round(g.uniform(0.2, 0.3), 3))
    scan = pipeline.simulate(n_bays=n_bays, n_lifts=n_lifts, resolution_deg=step, rng=seed)
    t0 = time.perf_counter()
    report = pipeline.inspect(scan.cloud)
    seconds = time.perf_counter() - t0
    crit = [f for f in report.findings if str(f.severity) in ("critical", "Severity.CRITICAL")]
    miss = [
        f for f in report.findings if f.defect.startswith("missing_") or f.defect == "oversized_bay"
    ]
    judged = report.extra.get("status", {}).get("judged", {})
    return {
        "seed": seed,
        "bays": n_bays,
        "lifts": n_lifts,
        "step_deg": step,
        "points": len(scan.cloud),
        "true_bays": len(scan.truth.bays),
        "report_bays": len(report.model.bays),
        "unmodelled_uprights": int(judged.get("unmodelled_uprights", 0)),
        "false_critical": len(crit),
        "false_missing": [f"{f.defect} {f.bay} {f.lift}" for f in miss],
        "not_observed": sum(f.defect == "not_observed" for f in report.findings),
        "verdict": verdict(report).verdict,
        "inspect_s": round(seconds, 1),
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    short = [r for r in rows if r["report_bays"] < r["true_bays"]]
    return {
        "cases": len(rows),
        "false_critical": sum(r["false_critical"] for r in rows),
        "false_missing": sum(len(r["false_missing"]) for r in rows),
        "cases_with_unmodelled_uprights": sum(r["unmodelled_uprights"] > 0 for r in rows),
        "cases_with_bays_lost": len(short),
        "lost_bays_judged_safe": sum(r["verdict"] == "safe" for r in short),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", choices=("tuned", "held-out", "both"), default="both")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    sets = {"tuned": TUNED, "held-out": HELD_OUT}
    chosen = list(sets) if args.seeds == "both" else [args.seeds]
    t0 = time.perf_counter()
    results: dict[str, Any] = {}
    for name in chosen:
        rows = []
        for seed in sets[name]:
            row = run_case(seed)
            print(f"{name} seed {seed}: {json.dumps(row)}", flush=True)
            rows.append(row)
        results[name] = {"summary": summarise(rows), "cases": rows}
    argv_used = sys.argv[1:] if argv is None else argv
    doc = {
        "command": command_line("bench_sparse.py", argv_used),
        "source": src_state(),
        "load_average": list(os.getloadavg()),
        "seconds": round(time.perf_counter() - t0, 1),
        **results,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_sparse.json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    md = report_header(
        "Sparse scans",
        "Clean scaffolds scanned at 0.2-0.3 degree steps, inspected blind (see the module "
        "docstring of `benchmarks/bench_sparse.py`): every critical finding is false.",
        command=doc["command"],
    )
    md += f"Load average at the end: {', '.join(f'{x:.1f}' for x in doc['load_average'])}.\n\n"
    keys = list(summarise([]).keys())
    md += "| set | " + " | ".join(keys) + " |\n| --- |" + " --- |" * len(keys) + "\n"
    for name, res in results.items():
        md += f"| {name} | " + " | ".join(str(res["summary"][k]) for k in keys) + " |\n"
    md += "\n| set | seed | bays x lifts | step | points | bays report/truth | unmodelled "
    md += "| false | verdict |\n"
    md += "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    for name, res in results.items():
        for r in res["cases"]:
            md += (
                f"| {name} | {r['seed']} | {r['bays']} x {r['lifts']} | {r['step_deg']} | "
                f"{r['points']:,} | {r['report_bays']}/{r['true_bays']} | "
                f"{r['unmodelled_uprights']} | {', '.join(r['false_missing']) or '-'} | "
                f"{r['verdict']} |\n"
            )
    (out / "bench_sparse.md").write_text(md)
    print(f"bench_sparse: {json.dumps({k: v['summary'] for k, v in results.items()})}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
