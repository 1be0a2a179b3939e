"""Benchmark: read a 10 M point LAS and binary PLY; peak memory of the chunked LAS read.

Writes ``benchmarks/results/bench_io.json`` and prints one summary line. Run it as
``python benchmarks/bench_io.py [--points N]``. The LAS memory figure is measured in a fresh
child process (a process's peak only grows), as the peak RSS increase over the process before the
read (``VmHWM`` - ``VmRSS`` from /proc), compared with the size of the returned xyz array.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.io import read_cloud, write_cloud

TARGET_S = {"las": 3.0, "ply": 2.0}
RESULTS = Path(__file__).resolve().parent / "results" / "bench_io.json"


def scaffold_like(n: int, *, rng: int = 0) -> PointCloud:
    """Points on vertical and horizontal tubes of a 40 m x 20 m facade at site-grid offsets."""
    gen = np.random.default_rng(rng)
    k = gen.integers(0, 2, n)  # 0: upright, 1: ledger
    bay = gen.integers(0, 16, n).astype(np.float64) * 2.5
    lift = gen.integers(0, 10, n).astype(np.float64) * 2.0
    t = gen.random(n)
    ang = gen.random(n) * 2 * np.pi
    r = 0.024
    x = np.where(k == 0, bay, bay + 2.5 * t) + r * np.cos(ang)
    y = r * np.sin(ang) + gen.integers(0, 2, n) * 1.2
    z = np.where(k == 0, 20.0 * t, lift) + r * np.sin(ang)
    xyz = np.column_stack([835000.0 + x, 817000.0 + y, z]) + gen.normal(0, 0.002, (n, 3))
    return PointCloud(
        xyz,
        {"intensity": gen.integers(0, 4096, n), "label": (k + 1).astype(np.uint8)},
        copy=False,
    )


def _peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: kB


def _best_of(path: Path, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        cloud = read_cloud(path)
        best = min(best, time.perf_counter() - t0)
        del cloud
    return best


def _proc_status_bytes(key: str) -> int:
    """``VmRSS`` / ``VmHWM`` of this process from /proc (Linux); ru_maxrss is inherited from the
    parent across fork + exec, so a child cannot use it for a baseline."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return _peak_rss_bytes()


def _child_memory(path: str) -> None:
    """Run in a fresh process: print the peak RSS growth of one read and the xyz size."""
    before = _proc_status_bytes("VmRSS")
    cloud = read_cloud(path)
    after = _proc_status_bytes("VmHWM")
    print(json.dumps({"delta": after - before, "xyz": cloud.xyz.nbytes, "n": len(cloud)}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--child-memory", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_memory:
        _child_memory(args.child_memory)
        return
    n = args.points
    with tempfile.TemporaryDirectory() as tmp:
        cloud = scaffold_like(n)
        paths = {"las": Path(tmp) / "scan.las", "ply": Path(tmp) / "scan.ply"}
        sizes = {}
        for fmt, p in paths.items():
            write_cloud(cloud, p)
            sizes[fmt] = p.stat().st_size
        del cloud
        child = subprocess.run(
            [sys.executable, __file__, "--child-memory", str(paths["las"])],
            capture_output=True,
            text=True,
            check=True,
        )
        mem = json.loads(child.stdout)
        times = {fmt: _best_of(p, args.repeats) for fmt, p in paths.items()}
    peak = _peak_rss_bytes()
    result = {
        "points": n,
        "read_s": times,
        "target_s": TARGET_S,
        "file_bytes": sizes,
        "peak_rss_bytes": peak,
        "las_read_rss_delta_bytes": mem["delta"],
        "las_xyz_bytes": mem["xyz"],
        "las_read_rss_over_xyz": mem["delta"] / mem["xyz"],
        "cpu_count": __import__("os").cpu_count(),
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    m = f"{n / 1e6:g}M"
    print(
        f"bench_io: las {m} read {times['las']:.2f} s (target <= {TARGET_S['las']:g} s), "
        f"ply {m} read {times['ply']:.2f} s (target <= {TARGET_S['ply']:g} s), "
        f"peak {peak / 1e9:.1f} GB; LAS read RSS +{mem['delta'] / 1e9:.2f} GB "
        f"= {mem['delta'] / mem['xyz']:.2f}x its xyz ({mem['xyz'] / 1e9:.2f} GB)"
    )


if __name__ == "__main__":
    main()
