"""Benchmark: a simulated site of several scaffolds at 10 M, 25 M and 50 M points, inspected in
tiles from its LAZ file on 1 and 2 Dask workers: peak memory, wall time, speed-up, and the time
per million points as the site grows.

Writes ``benchmarks/results/bench_large.json`` and ``bench_large.md`` (or ``--out STEM``) and
prints one summary line. Run it as ``python benchmarks/bench_large.py [--sizes 10,25,50]
[--workers 1,2] [--tile 20] [--quick]`` (``--quick``: 10 M only).

The site: ``k`` straight scaffolds (8 bays x 2 lifts, each with its stair bay, before its own
building) 80 m apart at several yaws, each simulated and scanned by itself (terrestrial
stations, 2 mm noise, clutter) at the angular step that gives the size wanted, appended one by
one to one LAZ file (the whole site is never in memory). Each inspection runs ``scaffscan inspect
SITE.laz --tile M --workers N`` in a fresh process; its peak memory is the largest sum of the
resident sets of that process and its children (the Dask workers), sampled every 0.2 s. The
machine's load average is recorded beside every time: on a shared machine the times and the
speed-up are only as good as the load allows.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import laspy
import numpy as np
import psutil

from _provenance import json_default, machine, report_header, src_state
from scaffscan.pipeline import simulate

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
POINTS_PER_SCAFFOLD = 2.5e6
"""About this many points per scaffold: a site of N points holds ceil(N / this) scaffolds."""
REFERENCE = (19.18e6, 0.05)
"""An 8 x 2 scaffold's scan: this many points at this angular step (degrees); points go as the
inverse square of the step."""
TARGET = {"peak_gb_50m": 8.0, "flat_per_m": 0.2, "speedup_2": 1.7}


def write_site(path: Path, n_points: float, *, seed: int) -> dict[str, object]:
    """Simulate the site scaffold by scaffold and append each scan to ``path`` (LAZ)."""
    k = max(1, int(np.ceil(n_points / POINTS_PER_SCAFFOLD)))
    step = REFERENCE[1] * float(np.sqrt(REFERENCE[0] / (n_points / k)))
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.add_extra_dim(laspy.ExtraBytesParams(name="station", type=np.int16))
    header.scales = np.array([0.0005, 0.0005, 0.0005])
    header.offsets = np.array([0.0, 0.0, 0.0])
    total, specs = 0, []
    with laspy.open(path, mode="w", header=header) as writer:
        for i in range(k):
            yaw = float((0.0, 30.0, -45.0, 90.0, 15.0)[i % 5])
            offset = (80.0 * i, 25.0 * (i % 2), 0.0)
            scan = simulate(
                n_bays=8,
                n_lifts=2,
                rng=seed + i,
                resolution_deg=step,
                yaw_deg=yaw,
                offset=offset,
                defects=["missing_toe_board"] if i % 2 else [],
            )
            c = scan.cloud
            pts = laspy.ScaleAwarePointRecord.zeros(len(c), header=header)
            pts.x, pts.y, pts.z = c.xyz[:, 0], c.xyz[:, 1], c.xyz[:, 2]
            pts.station = c["station"].astype(np.int16)
            writer.write_points(pts)
            total += len(c)
            n_bays = len(scan.truth.bays)
            specs.append({"yaw_deg": yaw, "offset": offset, "points": len(c), "bays": n_bays})
            del scan, c, pts
    return {"scaffolds": k, "step_deg": round(step, 4), "points": total, "each": specs}


def _tree_rss(proc: psutil.Process) -> int:
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        with contextlib.suppress(psutil.Error):
            total += p.memory_info().rss
    return total


def run_inspect(site: Path, out: Path, *, tile: float, workers: int | None) -> dict[str, object]:
    """``scaffscan inspect`` in a fresh process: wall time, peak memory of its tree, the load."""
    cmd = [sys.executable, "-m", "scaffscan", "inspect", str(site), "--out", str(out)]
    cmd += ["--tile", str(tile), "--formats", "", "--json"]
    if workers is not None:
        cmd += ["--workers", str(workers)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    ps = psutil.Process(proc.pid)
    peak = [0]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            with contextlib.suppress(psutil.Error):
                peak[0] = max(peak[0], _tree_rss(ps))
            time.sleep(0.2)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    done.set()
    th.join()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {stderr.decode()[-2000:]}")
    json.loads(stdout.decode().strip().splitlines()[-1])  # the CLI's summary line
    report = json.loads((out / "report.json").read_text())
    return {
        "workers": workers,
        "wall_s": round(wall, 2),
        "peak_rss_gb": round(peak[0] / 2**30, 3),
        "load_before": round(load0, 2),
        "load_after": round(os.getloadavg()[0], 2),
        "components": len(report["components"]),
        "bays": len(report["bays"]),
        "findings": len(report["findings"]),
        "scaffolds": len(report["metadata"].get("scaffolds", [])),
        "tiles": sum(len(s["tiles"]) for s in report["metadata"].get("scaffolds", [])),
        "report": report,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="10,25,50", help="site sizes, millions of points")
    ap.add_argument("--workers", default="1,2", help="Dask worker counts to run")
    ap.add_argument("--tile", type=float, default=30.0, help="tile length, metres")
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="10 M points only")
    ap.add_argument("--out", default=str(RESULTS / "bench_large"), help="output stem")
    ap.add_argument("--keep", help="a folder to write the sites to (and keep them)")
    args = ap.parse_args(argv)
    sizes = [10.0] if args.quick else [float(s) for s in args.sizes.split(",")]
    workers = [int(w) for w in args.workers.split(",")]
    command = "python benchmarks/bench_large.py " + " ".join(argv or sys.argv[1:])
    rows = []
    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench-large-"))
    folder.mkdir(parents=True, exist_ok=True)
    for size in sizes:
        site = folder / f"site-{size:g}m.laz"
        t0 = time.perf_counter()
        spec = write_site(site, size * 1e6, seed=args.seed)
        made = time.perf_counter() - t0
        print(
            f"site {size:g}M: {spec['points']} points, {spec['scaffolds']} scaffolds, "
            f"{made:.0f} s to simulate and write",
            flush=True,
        )
        runs = []
        for w in workers:
            r = run_inspect(site, folder / f"out-{size:g}m-{w}", tile=args.tile, workers=w)
            print(
                f"  {w} worker(s): {r['wall_s']} s, peak {r['peak_rss_gb']} GB, load "
                f"{r['load_before']}-{r['load_after']}",
                flush=True,
            )
            runs.append(r)
        same = all(
            {k: v for k, v in r["report"].items() if k != "input"}
            == {k: v for k, v in runs[0]["report"].items() if k != "input"}
            for r in runs
        )
        for r in runs:
            r.pop("report")
        rows.append(
            {
                "size_m": size,
                "site": spec,
                "file_mb": round(site.stat().st_size / 2**20, 1),
                "simulate_write_s": round(made, 1),
                "runs": runs,
                "reports_identical": same,
            }
        )
        if not args.keep:
            site.unlink()
    for row in rows:
        n = row["site"]["points"] / 1e6
        for r in row["runs"]:
            r["s_per_m_points"] = round(r["wall_s"] / n, 3)
        by = {r["workers"]: r["wall_s"] for r in row["runs"]}
        row["speedup_2"] = round(by[1] / by[2], 3) if 1 in by and 2 in by else None
    doc = {
        "benchmark": "bench_large",
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": command,
        "machine": machine(),
        "src": src_state(),
        "tile_m": args.tile,
        "targets": TARGET,
        "rows": rows,
    }
    stem = Path(args.out)
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_suffix(".json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    stem.with_suffix(".md").write_text(_markdown(doc, command))
    last = rows[-1]
    print(
        f"bench_large: {last['site']['points'] / 1e6:.1f}M points, peak "
        f"{max(r['peak_rss_gb'] for r in last['runs'])} GB, speed-up 2 workers "
        f"{last['speedup_2']}, reports identical {all(r['reports_identical'] for r in rows)}"
    )
    return 0


def _markdown(doc: dict, command: str) -> str:
    out = [
        report_header(
            "Large sites: tiled inspection on 1 and 2 Dask workers",
            "A simulated site of several 8 x 2 scaffolds (each before its building, 80 m apart) "
            "written to one LAZ file and inspected from it with `inspect --tile "
            f"{doc['tile_m']:g} --workers N`: wall time, peak memory of the process and its "
            "workers, the speed-up from 1 to 2 workers and the time per million points. The "
            "load average is that of the whole machine, which others share: a load above 2 on "
            "2 cores leaves the workers less than a core each.",
            command=command,
        ),
        "| site | scaffolds | points | LAZ MB | workers | wall s | s per M points | peak GB "
        "| load | tiles | bays | findings |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in doc["rows"]:
        for r in row["runs"]:
            out.append(
                f"| {row['size_m']:g} M | {row['site']['scaffolds']} | "
                f"{row['site']['points']:,} | {row['file_mb']} | {r['workers']} | {r['wall_s']} | "
                f"{r['s_per_m_points']} | {r['peak_rss_gb']} | {r['load_before']}-"
                f"{r['load_after']} | {r['tiles']} | {r['bays']} | {r['findings']} |"
            )
    out += ["", "| site | speed-up 1 -> 2 workers | reports identical |", "| --- | --- | --- |"]
    for row in doc["rows"]:
        out.append(f"| {row['size_m']:g} M | {row['speedup_2']} | {row['reports_identical']} |")
    t = doc["targets"]
    out += [
        "",
        f"Targets: peak memory at 50 M points <= {t['peak_gb_50m']:g} GB; time per million "
        f"points flat within {t['flat_per_m']:.0%} from 10 M to 50 M; >= {t['speedup_2']}x from "
        "1 to 2 workers (on a quiet machine).",
        "",
    ]
    return "\n".join(out)


if __name__ == "__main__":
    raise SystemExit(main())
