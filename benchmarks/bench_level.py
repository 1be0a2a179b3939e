"""Levelling benchmark: level_cloud's time on 10M points and its masks on simulated scans.

Speed: ``big`` (``generate_scaffold(n_bays=6, n_lifts=3, rng=0)``, ``build_site(rng=0)``,
``scan_tls(site, angular_resolution_deg=0.07, rng=0)``, about 10M points): the first call in the
process (``cold_s``: it includes importing scipy.sparse and pykdtree), then the best of two
more (``warm_s``), with the process CPU time of that best run (``cpu_s``, both cores counted).

Masks: for each scan, on the points that survive the 1 cm voxel step, ``kept`` is the fraction
of scaffold points (simulator ``label`` > 0) in the ``scaffold`` mask and ``removed`` the
fraction of background points out of it. Scans (:func:`scaffscan.pipeline.simulate`): TLS at
0.1, 0.15, 0.2 and 0.3 degrees (2 bays x 1 lift: its wall once took the vertical), TLS 15 mm noise,
TLS without clutter or people (4 x 2), TLS placed in site-grid coordinates with a 37 degree yaw and
a 10 degree tilt (5 x 2), a tall narrow one (1 x 4), a long one (8 x 1), SLAM at its default
0.2 degrees and at 0.4 degrees (15 mm noise, two passes with drift), and SLAM placed (4 x 4).

Run: ``python benchmarks/bench_level.py [--quick]`` (``--quick`` skips the 10M-point scan).
Writes ``benchmarks/results/bench_level.json`` and prints one summary line last.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan import pipeline
from scaffscan.cloud import PointCloud
from scaffscan.detect import level_cloud
from scaffscan.synth import build_site, generate_scaffold, scan_tls

GRID = (835000.0, 817000.0, 35.0)

SCANS: dict[str, dict[str, Any]] = {
    "tls_0.1": {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.1, "rng": 8},
    "tls_0.15": {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.15, "rng": 8},
    "tls_0.2": {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.2, "rng": 8},
    "tls_0.3": {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.3, "rng": 8},
    "tls_15mm": {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.3, "noise": 0.015, "rng": 15},
    "tls_no_clutter": {
        "n_bays": 4,
        "n_lifts": 2,
        "resolution_deg": 0.15,
        "clutter": False,
        "rng": 4,
    },
    "tls_placed": {
        "n_bays": 5,
        "n_lifts": 2,
        "resolution_deg": 0.15,
        "yaw_deg": 37.0,
        "tilt_deg": 10.0,
        "offset": GRID,
        "rng": 9,
    },
    "tls_1x4": {"n_bays": 1, "n_lifts": 4, "resolution_deg": 0.2, "rng": 2},
    "tls_8x1": {"n_bays": 8, "n_lifts": 1, "resolution_deg": 0.15, "rng": 3},
    "slam_0.2": {"n_bays": 2, "n_lifts": 2, "scanner": "slam", "rng": 10},
    "slam_0.4": {"n_bays": 3, "n_lifts": 2, "scanner": "slam", "resolution_deg": 0.4, "rng": 11},
    "slam_placed": {
        "n_bays": 4,
        "n_lifts": 4,
        "scanner": "slam",
        "resolution_deg": 0.4,
        "yaw_deg": 200.0,
        "tilt_deg": 8.0,
        "offset": GRID,
        "rng": 14,
    },
}


def fractions(cloud: PointCloud, label: np.ndarray) -> dict[str, Any]:
    """Level ``cloud`` and score its scaffold mask against the per-point ``label``."""
    t0 = time.perf_counter()
    lev = level_cloud(cloud, rng=0)
    dt = time.perf_counter() - t0
    truth = label[lev.cloud["input_index"]] > 0
    sc = lev.masks["scaffold"]
    return {
        "n_points": len(cloud),
        "n_voxel": len(lev.cloud),
        "n_scaffold_truth": int(truth.sum()),
        "n_scaffold_mask": int(sc.sum()),
        "kept": float(sc[truth].mean()) if truth.any() else float("nan"),
        "removed": float((~sc[~truth]).mean()),
        "lost_to": {k: int((v & truth).sum()) for k, v in lev.masks.items() if k != "scaffold"},
        "wall_seen": bool(lev.masks["wall"].any()),
        "level_s": dt,
    }


def run_scan(name: str) -> dict[str, Any]:
    sim = pipeline.simulate(**SCANS[name])
    label = np.asarray(sim.cloud["label"])
    bare = sim.cloud.without_fields("label", "component")
    return fractions(bare, label)


def run_big() -> dict[str, Any]:
    model = generate_scaffold(n_bays=6, n_lifts=3, rng=0)
    site = build_site(model, rng=0)
    cloud = scan_tls(site, angular_resolution_deg=0.07, rng=0)
    label = np.asarray(cloud["label"])
    bare = cloud.without_fields("label", "component")
    t0 = time.perf_counter()
    level_cloud(bare, rng=0)
    cold = time.perf_counter() - t0
    warm, cpu = float("inf"), float("inf")
    for _ in range(2):
        c0, t0 = time.process_time(), time.perf_counter()
        level_cloud(bare, rng=0)
        t = time.perf_counter() - t0
        if t < warm:
            warm, cpu = t, time.process_time() - c0
    res = fractions(bare, label)
    res.update(cold_s=cold, warm_s=warm, cpu_s=cpu)
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the 10M-point speed scan")
    ap.add_argument("--scans", nargs="*", default=None, help="only these scans")
    args = ap.parse_args()
    names = args.scans if args.scans is not None else list(SCANS)
    results: dict[str, Any] = {}
    for name in names:
        r = run_scan(name)
        results[name] = r
        print(
            f"{name}: {r['n_points']} points ({r['n_voxel']} after the voxel step), "
            f"kept {r['kept']:.4f}, removed {r['removed']:.4f}, {r['level_s']:.2f} s"
        )
    if not args.quick:
        r = run_big()
        results["big"] = r
        print(
            f"big: {r['n_points']} points, cold {r['cold_s']:.2f} s, warm {r['warm_s']:.2f} s "
            f"(cpu {r['cpu_s']:.2f} s), kept {r['kept']:.4f}, removed {r['removed']:.4f}"
        )
    out = Path(__file__).parent / "results" / "bench_level.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=1, default=float))
    scans = [r for k, r in results.items() if k != "big"]
    parts = []
    if scans:
        parts.append(
            f"{len(scans)} scans: kept min {min(r['kept'] for r in scans):.4f}, "
            f"removed min {min(r['removed'] for r in scans):.4f}, "
            f"empty scaffold masks {sum(r['n_scaffold_mask'] == 0 for r in scans)}"
        )
    if "big" in results:
        b = results["big"]
        parts.append(f"big {b['n_points'] / 1e6:.1f}M points {b['warm_s']:.2f} s")
    print("bench_level: " + "; ".join(parts))


if __name__ == "__main__":
    main()
