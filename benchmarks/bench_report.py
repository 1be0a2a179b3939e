"""report.html of a large site: its size and how long headless chromium takes to show it.

A 5-bay, 2-lift scaffold at site-grid coordinates, its surfaces sampled into a cloud of
10 million points (2 mm noise) plus background, with findings on it; report.html is rendered
with the default subset of the cloud and loaded from ``file://`` in Debian's chromium
(Playwright, software WebGL) until the 3D view has drawn its first frame. Targets: <= 15 MB
and <= 3 s. There is nothing tuned here, so no held-out split: the figures are of one scene,
several seeds.

    python benchmarks/bench_report.py [--quick] [--points N] [--seeds 0,1,2] [--loads 3]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _provenance import command_line, json_default, machine, report_header, src_state
from scaffscan.cloud import PointCloud
from scaffscan.geometry import RigidTransform
from scaffscan.model import Finding, InputInfo, ModelSource, Report, mesh_scaffold
from scaffscan.report import MAX_VIEW_POINTS, write_html
from scaffscan.synth import generate_scaffold

RESULTS = Path(__file__).resolve().parent / "results"
MAX_MB = 15.0
MAX_LOAD_S = 3.0


def make_site(n_points: int, seed: int) -> tuple[Report, PointCloud]:
    """The scene: a placed 5x2 scaffold, ``n_points`` sampled on it and around it, findings."""
    from dataclasses import replace

    rng = np.random.default_rng(seed)
    local = generate_scaffold(n_bays=5, n_lifts=2, rng=rng)
    place = RigidTransform.from_yaw_deg(30.0, translation=(835000.0, 817000.0, 12.0))
    model = replace(local.transformed(place), source=ModelSource.AS_BUILT)
    mesh = mesh_scaffold(model, tube_sections=12)
    tri = mesh.vertices[mesh.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    n_on = int(n_points * 0.6)
    face = rng.choice(len(area), size=n_on, p=area / area.sum())
    u, v = rng.random(n_on), rng.random(n_on)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    on = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    on += rng.normal(scale=0.002, size=on.shape)
    bg = place.apply(rng.uniform([-5, -8, 0], [20, 6, 12], size=(n_points - n_on, 3)))
    cloud = PointCloud(np.vstack([on, bg]))
    findings = tuple(
        Finding(
            rule="guardrail.top_rail_height",
            defect="guardrail_height",
            severity=("critical", "major", "minor")[i % 3],
            location=c.shape.centre,
            message=f"finding {i}",
            bay=c.bay,
            components=(c.id,),
            measured=0.8,
            limit=0.95,
            unit="m",
            clause="EN 13374",
        )
        for i, c in enumerate(model.of_kind("guardrail")[:8])
    )
    status = {
        "bays": [
            {"bay": b.id, "status": "unsafe" if i < 3 else "safe", "findings": [], "lifts": []}
            for i, b in enumerate(model.bays)
        ]
    }
    info = InputInfo(path="site-10M.laz", format="laz", n_points=len(cloud))
    extra = {"rules": {"id": "en"}, "status": status}
    return Report(model, findings=findings, input=info, extra=extra), cloud


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def load_seconds(path: Path, chromium: str, loads: int) -> list[float]:
    """Seconds from navigation to the 3D view's first frame, ``loads`` fresh pages."""
    from playwright.sync_api import sync_playwright

    out = []
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=chromium,
            args=[
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--ignore-gpu-blocklist",
            ],
        )
        for _ in range(loads):
            page = b.new_page(viewport={"width": 1280, "height": 900})
            page.goto(path.as_uri())
            page.wait_for_function(
                "window.scaffscanView && window.scaffscanView.frames >= 1", timeout=120_000
            )
            # navigation start to the first frame drawn, on the page's own clock
            ms = page.evaluate("window.scaffscanView.ms.since_navigation")
            out.append(float(ms) / 1000.0)
            page.close()
        b.close()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1M points, one seed, one load")
    ap.add_argument("--points", type=int, default=None, help="points in the cloud")
    ap.add_argument("--seeds", default=None, help="comma list of seeds (default 0,1,2)")
    ap.add_argument("--loads", type=int, default=None, help="page loads per seed (default 3)")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    n = args.points or (1_000_000 if args.quick else 10_000_000)
    seeds = [int(s) for s in (args.seeds or ("0" if args.quick else "0,1,2")).split(",")]
    loads = args.loads or (1 if args.quick else 3)
    chromium = _chromium()
    if chromium is None:
        print("bench_report: no chromium (apt-get install chromium)", file=sys.stderr)
        return 2
    # the floor: an empty report (no model, no cloud) in the same browser, same machine, same
    # moment; what it takes is WebGL start-up and three.js, not the data
    from scaffscan.model import ScaffoldModel

    with tempfile.TemporaryDirectory() as tmp:
        empty = Path(tmp) / "empty.html"
        write_html(Report(ScaffoldModel()), empty)
        floor = load_seconds(empty, chromium, loads)
    floor_s = float(np.median(floor))
    print(f"floor: an empty report.html loads in {floor_s:.2f} s (median of {loads})", flush=True)
    records: list[dict[str, Any]] = []
    for seed in seeds:
        report, cloud = make_site(n, seed)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "report.html"
            t0 = time.perf_counter()
            write_html(report, path, cloud=cloud, rng=seed)
            render_s = time.perf_counter() - t0
            size_mb = path.stat().st_size / 1e6
            times = load_seconds(path, chromium, loads)
        rec = {
            "seed": seed,
            "points": len(cloud),
            "view_points": min(len(cloud), MAX_VIEW_POINTS),
            "size_mb": round(size_mb, 2),
            "render_s": round(render_s, 2),
            "load_s": [round(t, 2) for t in times],
            "load_s_median": round(float(np.median(times)), 2),
        }
        records.append(rec)
        print(
            f"seed {seed}: {len(cloud):,} points, report.html {size_mb:.1f} MB written in "
            f"{render_s:.1f} s, loads in {rec['load_s_median']:.2f} s (median of {loads})",
            flush=True,
        )
    size = max(r["size_mb"] for r in records)
    load = float(np.median([t for r in records for t in r["load_s"]]))
    try:
        load_avg = os.getloadavg()[0]
    except OSError:
        load_avg = None
    result = {
        "benchmark": "bench_report",
        "quick": args.quick,
        "points": n,
        "records": records,
        "targets": [
            {"name": "report.html MB", "value": size, "limit": MAX_MB, "met": size <= MAX_MB},
            {
                "name": "load seconds (median)",
                "value": round(load, 2),
                "limit": MAX_LOAD_S,
                "met": load <= MAX_LOAD_S,
            },
        ],
        "floor_load_s": [round(t, 2) for t in floor],
        "machine": machine(),
        "load_average_1min": load_avg,
        "src": src_state(),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "bench_report_quick" if args.quick else "bench_report"
    (out / f"{name}.json").write_text(json.dumps(result, indent=2, default=json_default) + "\n")
    cmd = command_line("bench_report.py", sys.argv[1:] if argv is None else argv)
    md = [
        report_header(
            "report.html of a large site",
            "Size of report.html and its load time in headless chromium (software WebGL), "
            "from navigation to the 3D view's first frame.",
            command=cmd,
        ),
        "",
        f"Machine load average (1 min) at the end: {load_avg:.1f}." if load_avg else "",
        "",
        f"Floor: an empty report.html (no model, no cloud: WebGL start-up and three.js only) "
        f"loads in {floor_s:.2f} s (median of {loads}) in the same browser at the same time.",
        "",
        "| seed | points | drawn | report.html | written in | load (median) |",
        "| --- | --- | --- | --- | --- | --- |",
        *(
            f"| {r['seed']} | {r['points']:,} | {r['view_points']:,} | {r['size_mb']:.1f} MB | "
            f"{r['render_s']:.1f} s | {r['load_s_median']:.2f} s |"
            for r in records
        ),
        "",
        f"Targets: report.html <= {MAX_MB:.0f} MB: {size:.1f} MB "
        f"({'met' if size <= MAX_MB else 'not met'}); load <= {MAX_LOAD_S:.0f} s: {load:.2f} s "
        f"({'met' if load <= MAX_LOAD_S else 'not met'}).",
        "",
    ]
    (out / f"{name}.md").write_text("\n".join(md))
    print(
        f"bench_report: {n:,} points, report.html {size:.1f} MB (<= {MAX_MB:.0f}), "
        f"load {load:.2f} s (<= {MAX_LOAD_S:.0f}; empty page {floor_s:.2f} s) on {machine()}, "
        f"load average {load_avg}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
