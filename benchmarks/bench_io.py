"""Benchmark: read a 10 M point LAS, LAZ and binary PLY; peak memory of the chunked LAS / LAZ
read.

Writes ``benchmarks/results/bench_io.json`` and ``bench_io.md`` (or ``--out STEM``) and prints
one summary line. Run it as ``python benchmarks/bench_io.py [--points N] [--formats las,laz,ply]
[--repeats R] [--out STEM]``. Each time is the best of ``R`` reads with :func:`read_cloud`, the
load average beside it. The memory figures are measured in a fresh child process (a process's
peak only grows), as the peak RSS increase over the process before the read (``VmHWM`` -
``VmRSS`` from /proc), compared with the size of the returned xyz array; a LAZ's points are
decoded by lazrs in a forked child of the reader, whose pages are not in that figure (it holds
two chunks of raw records, shared with the reader).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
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
HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
FORMATS = ("las", "laz", "ply")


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
    ap.add_argument("--formats", default=",".join(FORMATS), help="comma-separated: las,laz,ply")
    ap.add_argument("--out", default="bench_io", help="results file stem")
    ap.add_argument("--child-memory", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_memory:
        _child_memory(args.child_memory)
        return
    sys.path.insert(0, str(HERE))
    from _provenance import command_line, machine, report_header, src_state

    formats = [f for f in args.formats.split(",") if f]
    n = args.points
    mem: dict[str, dict[str, int]] = {}
    times: dict[str, float] = {}
    loads: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cloud = scaffold_like(n)
        paths = {fmt: Path(tmp) / f"scan.{fmt}" for fmt in formats}
        sizes = {}
        for fmt, p in paths.items():
            write_cloud(cloud, p)
            sizes[fmt] = p.stat().st_size
        del cloud
        for fmt in ("las", "laz"):
            if fmt in paths:
                child = subprocess.run(
                    [sys.executable, __file__, "--child-memory", str(paths[fmt])],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                mem[fmt] = json.loads(child.stdout)
        for fmt, p in paths.items():
            times[fmt] = _best_of(p, args.repeats)
            loads[fmt] = os.getloadavg()[0]
    peak = _peak_rss_bytes()
    command = command_line("bench_io.py", sys.argv[1:])
    result = {
        "command": command,
        "machine": machine(),
        "date": datetime.date.today().isoformat(),
        "source": src_state(),
        "points": n,
        "repeats": args.repeats,
        "read_s": times,
        "load_1min": loads,
        "target_s": {f: t for f, t in TARGET_S.items() if f in times},
        "file_bytes": sizes,
        "peak_rss_bytes": peak,
        "read_rss_delta_bytes": {f: m["delta"] for f, m in mem.items()},
        "xyz_bytes": {f: m["xyz"] for f, m in mem.items()},
        "read_rss_over_xyz": {f: m["delta"] / m["xyz"] for f, m in mem.items()},
        "cpu_count": os.cpu_count(),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{args.out}.json").write_text(json.dumps(result, indent=2) + "\n")
    m = f"{n / 1e6:g}M"
    rows = [
        f"| {f} | {sizes[f] / 1e6:.0f} | {times[f]:.2f} | {loads[f]:.1f} | "
        + (f"{TARGET_S[f]:g}" if f in TARGET_S else "—")
        + " | "
        + (
            f"{mem[f]['delta'] / 1e9:.2f} ({mem[f]['delta'] / mem[f]['xyz']:.2f}x xyz)"
            if f in mem
            else "—"
        )
        + " |"
        for f in times
    ]
    about = (
        f"Best of {args.repeats} reads with `read_cloud` of {m} points on scaffold tubes at "
        "site-grid offsets, as scaffscan writes them; the load average (1 min) after each "
        "format's reads. The machine is shared: times under load are not targets met."
    )
    (RESULTS / f"{args.out}.md").write_text(
        report_header("Reader speed", about, command=command)
        + "| format | MB | read s | load | target s | read RSS growth, GB |\n"
        + "| --- | ---: | ---: | ---: | ---: | ---: |\n"
        + "\n".join(rows)
        + "\n"
    )
    print(
        f"bench_io: {m} points, "
        + ", ".join(f"{f} read {t:.2f} s (load {loads[f]:.1f})" for f, t in times.items())
        + f"; peak {peak / 1e9:.1f} GB; "
        + ", ".join(
            f"{f} read RSS +{v['delta'] / 1e9:.2f} GB = {v['delta'] / v['xyz']:.2f}x its xyz"
            for f, v in mem.items()
        )
    )


if __name__ == "__main__":
    main()
