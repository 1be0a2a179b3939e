"""Benchmark: simulate a ~10M-point terrestrial scan of a 6-bay, 3-lift site (target <= 60 s).

Builds the site with ``generate_scaffold(n_bays=6, n_lifts=3)`` and ``build_site``, picks the
angular resolution that gives about 10M points from a coarse calibration scan (points grow as the
inverse square of the step), times ``scan_tls`` with the default stations (front stations and a
lift station), then times a default ``scan_slam`` of the same site.

Writes ``benchmarks/results/bench_simulate.json`` and prints one summary line.

    python benchmarks/bench_simulate.py [--points 10e6] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import resource
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import scaffscan.synth as synth
from scaffscan.synth import Site, default_stations, scan_slam, scan_tls

# internals, only to count the rays cast: the same windows scan_tls uses
from scaffscan.synth._scanner import RayCaster, region_of_interest
from scaffscan.synth._tls import _angle_grid

TARGET_S = 60.0
CALIBRATION_DEG = 0.25


def _site(seed: int) -> tuple[Site, str]:
    model = synth.generate_scaffold(n_bays=6, n_lifts=3, rng=seed)
    return synth.build_site(model, rng=seed), "generate_scaffold+build_site"


def _peak_rss_gb() -> float:
    # ru_maxrss is in kilobytes on Linux, bytes on macOS
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024**3 if sys.platform == "darwin" else 1024**2)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=float, default=10e6, help="points wanted from the TLS scan")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_simulate.json"))
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    site, source = _site(args.seed)
    build_s = time.perf_counter() - t0
    stations = default_stations(site)

    calib = scan_tls(site, stations=stations, angular_resolution_deg=CALIBRATION_DEG, rng=1)
    res = round(CALIBRATION_DEG * math.sqrt(len(calib) / args.points), 4)
    del calib

    fractions: list[float] = []
    t0 = time.perf_counter()
    tls = scan_tls(
        site,
        stations=stations,
        angular_resolution_deg=res,
        rng=args.seed,
        progress=fractions.append,
    )
    tls_s = time.perf_counter() - t0
    n_tls = len(tls)
    box = region_of_interest(site, RayCaster(site))
    rays = int(sum(len(a) * len(e) for a, e in (_angle_grid(h, box, res) for h in stations)))
    per_station = np.bincount(tls["station"]).tolist()
    del tls

    t0 = time.perf_counter()
    slam = scan_slam(site, rng=args.seed)
    slam_s = time.perf_counter() - t0
    n_slam, slam_passes = len(slam), int(slam["station"].max()) + 1
    del slam

    peak = _peak_rss_gb()
    result: dict[str, Any] = {
        "benchmark": "bench_simulate",
        "site": {"source": source, "n_bays": 6, "n_lifts": 3, "faces": len(site.mesh.faces)},
        "site_build_seconds": round(build_s, 3),
        "tls": {
            "points": n_tls,
            "seconds": round(tls_s, 3),
            "rays_cast": rays,
            "angular_resolution_deg": res,
            "stations": stations.round(3).tolist(),
            "points_per_station": per_station,
            "points_per_second": round(n_tls / tls_s),
            "progress_calls": len(fractions),
            "target_seconds": TARGET_S,
            "target_met": tls_s <= TARGET_S,
        },
        "slam": {"points": n_slam, "seconds": round(slam_s, 3), "passes": slam_passes},
        "peak_rss_gb": round(peak, 3),
        "machine": {"python": platform.python_version(), "cpus": _cpus()},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"bench_simulate: tls 6x3 site {n_tls / 1e6:.1f}M points in {tls_s:.1f} s "
        f"(target <= {TARGET_S:.0f} s, {res} deg, {rays / 1e6:.1f}M rays), "
        f"slam {n_slam / 1e6:.1f}M points in {slam_s:.1f} s, peak {peak:.1f} GB"
    )
    return 0 if tls_s <= TARGET_S else 1


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    raise SystemExit(main())
