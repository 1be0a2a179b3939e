"""Benchmark: where each terrestrial scanner stood, estimated from its own points.

For each TLS site of ``benchmarks/compliance_sites.py`` (the seeds there, and with
``--seed-offset`` other draws of every scene: held-out), the placed scan is simulated and
:func:`scaffscan.detect.locate_scanner` is run on each station's points (the ``station``
field) with no other knowledge; the estimate is compared with the simulator's station.
Reported: stations located, plan and height errors (max, median), and the reason of each
station not located (the stations standing on a lift are expected among them: the ground
they see lies too far below for its rows to give their height).

Writes ``benchmarks/results/bench_scanner_position.json`` and ``.md`` (``_heldoutN`` with an
offset) and prints one line per site and a summary line.

    python benchmarks/bench_scanner_position.py [--sites NAME,...] [--seed-offset N]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state
from compliance_sites import BY_NAME, SITES

RESULTS = Path(__file__).resolve().parent / "results"


def run_site(site: Any) -> dict[str, Any]:
    from scaffscan.detect import locate_scanner

    erected = site.erected(site.clean())
    cloud, _ = site.scan_and_counts(erected)
    heads = np.asarray(site.stations(erected))
    tag = np.asarray(cloud["station"])
    rows = []
    for i, head in enumerate(heads):
        t0 = time.perf_counter()
        got = locate_scanner(cloud.xyz[tag == i])
        row: dict[str, Any] = {"station": i, "true": head.tolist(), "on_lift": None}
        row["seconds"] = round(time.perf_counter() - t0, 1)
        if isinstance(got, np.ndarray):
            err = got - head
            row.update(located=True, plan_error_m=float(np.hypot(err[0], err[1])))
            row.update(height_error_m=float(abs(err[2])))
        else:
            row.update(located=False, reason=got.reason)
        rows.append(row)
    ground = float(np.percentile(cloud.xyz[:, 2], 1))
    for row in rows:
        row["on_lift"] = bool(row["true"][2] - ground > 2.5)
    return {"site": site.name, "seed": site.seed, "stations": rows}


def summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    st = [s for r in records for s in r["stations"]]
    got = [s for s in st if s["located"]]
    ground = [s for s in st if not s["on_lift"]]

    def spread(key: str) -> dict[str, float | None]:
        v = [s[key] for s in got]
        return {
            "max": round(max(v), 4) if v else None,
            "median": round(float(np.median(v)), 4) if v else None,
        }

    return {
        "stations": len(st),
        "located": len(got),
        "on the ground: located": f"{sum(s['located'] for s in ground)}/{len(ground)}",
        "on a lift: located": f"{sum(s['located'] for s in st if s['on_lift'])}/"
        f"{sum(s['on_lift'] for s in st)}",
        "plan error (m)": spread("plan_error_m"),
        "height error (m)": spread("height_error_m"),
        "not located, why": sorted({s["reason"] for s in st if not s["located"]}),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--sites", help="comma-separated site names (default: every TLS site)")
    ap.add_argument("--seed-offset", type=int, default=0, help="add this to every site's seed")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    chosen = [s for s in SITES if s.scanner == "tls" and not s.big]
    if args.sites:
        chosen = [BY_NAME[n.strip()] for n in args.sites.split(",") if n.strip()]
    if args.seed_offset:
        chosen = [replace(s, seed=s.seed + args.seed_offset) for s in chosen]
    t0 = time.perf_counter()
    records = []
    for site in chosen:
        rec = run_site(site)
        records.append(rec)
        errs = [
            f"{s['plan_error_m'] * 1000:.1f}/{s['height_error_m'] * 1000:.1f}"
            if s["located"]
            else "-"
            for s in rec["stations"]
        ]
        print(f"{site.name:<16} seed {site.seed:<5} plan/height mm: {' '.join(errs)}", flush=True)
    doc = {
        "benchmark": "bench_scanner_position",
        "seed_offset": args.seed_offset,
        "summary": summary(records),
        "sites": records,
        "wall_seconds": round(time.perf_counter() - t0, 1),
        "src": src_state(),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_scanner_position" + (f"_heldout{args.seed_offset}" if args.seed_offset else "")
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    about = (
        "Each terrestrial station of the compliance sites located from its own points alone "
        "(the inner edge of the ground it saw and its grid's rows there), against the "
        "simulator's station."
    )
    md = report_header(
        "Scanner positions from the points",
        about,
        command=command_line("bench_scanner_position.py", sys.argv[1:]),
    )
    md += "| figure | measured |\n| --- | --- |\n"
    md += "".join(f"| {k} | {v} |\n" for k, v in doc["summary"].items())
    (out / f"{stem}.md").write_text(md)
    print(f"bench_scanner_position: {json.dumps(doc['summary'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
