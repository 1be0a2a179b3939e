"""Semantic segmentation: per-class precision, recall, F1 and the confusion matrix of the shipped
classical segmenter, and the time it takes on a 10M-point scan.

Sets (each scan simulated with :func:`scaffscan.pipeline.training_scene`'s distributions, the
scanner forced):

- ``tuned-tls``, ``tuned-slam``: seeds 1000...; looked at while the features and the
  classifier's settings were chosen (the training scans are seeds 0 .. TRAIN_SCENES - 1);
- ``held-out-tls``, ``held-out-slam``: seeds 200000...; never looked at before this run;
- ``other-style``: held-out seeds 300000... scanned in a way no training scan was: terrestrial
  stations in front, at the ends and on every lift (``front+ends+lifts``), a coarser 0.25 to 0.3
  degree step, 6 to 10 mm range noise, always clutter and people, and two sheeted bays.

Scores pool every point of a set's scans (the ``semantic`` truth of the simulator: 0 background,
1 vertical, 2 horizontal, 3 platform incl. toe-boards, 4 stair, 5 raker, 6 bracing). ``--big``
also segments the 6 x 3 bay, 10M-point TLS site of ``sites.py`` (``tls-big-6x3``) and times it.

Run: ``python benchmarks/bench_segment.py [--quick] [--n N] [--big] [--jobs J]``; with
``--jobs`` above 1 the scans run J at a time (their seconds are then not a speed figure). Writes
``benchmarks/results/bench_segment[_quick].json`` and ``.md`` (``bench_segment_big`` with
``--sets "" --big``, the timing alone) and prints one summary line.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from _provenance import command_line, json_default, report_header, src_state
from scaffscan.model import SemanticClass
from scaffscan.pipeline import TRAIN_SCENES, simulate, training_scene
from scaffscan.segment import load_segmenter, segment_scores, segmenter_info

RESULTS = Path(__file__).resolve().parent / "results"
SETS: dict[str, tuple[int, str]] = {
    "tuned-tls": (1000, "tls"),
    "tuned-slam": (1100, "slam"),
    "held-out-tls": (200_000, "tls"),
    "held-out-slam": (210_000, "slam"),
    "other-style": (300_000, "style"),
}
"""Each set's first seed and its scanner."""
CLASSES = [s.name.lower() for s in SemanticClass]
TARGETS = {"tls_mean_f1": 0.95, "tls_class_f1": 0.90, "slam_mean_f1": 0.90, "big_seconds": 30.0}


def scene(seed: int, kind: str) -> dict[str, Any]:
    """Simulate options of one benchmark scan (see the module docstring)."""
    opts = training_scene(seed)
    g = np.random.default_rng([seed, 7])
    if kind == "tls":
        opts.update(scanner="tls", resolution_deg=float(g.uniform(0.09, 0.2)),
                    noise=float(g.uniform(0.001, 0.005)))  # fmt: skip
    elif kind == "slam":
        opts.update(scanner="slam", resolution_deg=float(g.uniform(0.3, 0.5)),
                    noise=float(g.uniform(0.008, 0.02)))  # fmt: skip
    else:
        n = int(opts["n_bays"])
        opts.update(scanner="tls", scan_plan="front+ends+lifts", clutter=True,
                    resolution_deg=float(g.uniform(0.25, 0.3)),
                    noise=float(g.uniform(0.006, 0.010)),
                    sheeted_bays=tuple(f"B{b}" for b in sorted({1, n})))  # fmt: skip
    return opts


def run_scan(job: tuple[str, int]) -> tuple[dict[str, Any], Any, Any]:
    """Simulate and segment one scan of set ``job[0]``, seed ``job[1]``."""
    name, seed = job
    opts = scene(seed, SETS[name][1])
    scan = simulate(**opts)
    seg = load_segmenter()
    t0 = time.perf_counter()
    p = seg.predict(scan.cloud)
    dt = time.perf_counter() - t0
    y = np.asarray(scan.cloud["label"])
    s = segment_scores(y, p)
    print(f"  {name} seed {seed}: {len(y):,} points, mean F1 {s.mean_f1:.3f}, {dt:.1f} s",
          file=sys.stderr, flush=True)  # fmt: skip
    row = {"seed": seed, "n_points": len(y), "seconds": round(dt, 2),
           "mean_f1": round(s.mean_f1, 4), "f1": s.to_dict()["f1"],
           "options": {k: v for k, v in opts.items() if k != "rng"}}  # fmt: skip
    return row, y, p


def run_sets(names: list[str], n: int, jobs: int) -> dict[str, Any]:
    todo = [(name, seed) for name in names for seed in range(SETS[name][0], SETS[name][0] + n)]
    if jobs > 1:
        with multiprocessing.Pool(jobs) as pool:
            done = pool.map(run_scan, todo, chunksize=1)
    else:
        done = [run_scan(job) for job in todo]
    out: dict[str, Any] = {}
    for name in names:
        rows = [d for job, d in zip(todo, done, strict=True) if job[0] == name]
        pooled = segment_scores(np.concatenate([r[1] for r in rows]),
                                np.concatenate([r[2] for r in rows]))  # fmt: skip
        first = SETS[name][0]
        out[name] = {"kind": SETS[name][1], "seeds": [first, first + n - 1],
                     "scores": pooled.to_dict(), "scans": [r[0] for r in rows]}  # fmt: skip
    return out


def run_big(seg: Any) -> dict[str, Any]:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from sites import SITES

    spec = next(s for s in SITES if s.big)
    scan = spec.simulate()
    t0 = time.perf_counter()
    p = seg.predict(scan.cloud)
    dt = time.perf_counter() - t0
    s = segment_scores(np.asarray(scan.cloud["label"]), p)
    return {"site": spec.name, "n_points": len(scan.cloud), "seconds": round(dt, 2),
            "load_before": os.getloadavg()[0], "scores": s.to_dict()}  # fmt: skip


def _table(scores: dict[str, Any]) -> str:
    rows = ["| class | precision | recall | F1 |", "| --- | --- | --- | --- |"]
    for i, c in enumerate(scores["classes"]):
        vals = [scores[k][i] for k in ("precision", "recall", "f1")]
        rows.append(f"| {c} | " + " | ".join("-" if v is None else f"{v:.3f}" for v in vals) + " |")
    rows.append(f"| **mean** | | | **{scores['mean_f1']:.3f}** |")
    conf = ["| true \\ predicted | " + " | ".join(scores["classes"]) + " |",
            "| --- " * (len(scores["classes"]) + 1) + "|"]  # fmt: skip
    for c, row in zip(scores["classes"], scores["confusion"], strict=True):
        conf.append(f"| {c} | " + " | ".join(f"{v:,}" for v in row) + " |")
    return "\n".join(rows) + "\n\nConfusion (points):\n\n" + "\n".join(conf) + "\n"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two scans per set")
    ap.add_argument("--n", type=int, default=None, help="scans per set (default 4)")
    ap.add_argument("--sets", default=",".join(SETS), help="comma-separated set names")
    ap.add_argument("--big", action="store_true", help="also time the 10M-point site")
    ap.add_argument("--jobs", type=int, default=1, help="scans simulated and segmented at once")
    args = ap.parse_args(argv)
    n = args.n or (2 if args.quick else 4)
    seg = load_segmenter()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    sets = run_sets(args.sets.split(","), n, args.jobs) if args.sets else {}
    big = run_big(seg) if args.big else None
    result = {
        "command": command_line("bench_segment.py", argv),
        "src": src_state(),
        "load_average": {"start": load0, "end": os.getloadavg()},
        "cores": os.cpu_count(),
        "segmenter": {k: v for k, v in segmenter_info().items() if k != "sha256"},
        "train_scenes": TRAIN_SCENES,
        "targets": TARGETS,
        "sets": sets,
        "big": big,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    stem = "bench_segment_quick" if args.quick else "bench_segment"
    if not args.sets:  # the 10M-point timing alone
        stem = "bench_segment_big"
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{stem}.json").write_text(json.dumps(result, indent=1, default=json_default))
    md = [report_header("Semantic segmentation: the classical segmenter",
                        "Per-class scores on simulated scans the training never saw "
                        "(see the benchmark's docstring for the sets).",
                        command=result["command"])]  # fmt: skip
    md.append(f"Load average {load0[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, "
              f"on {os.cpu_count()} cores (timings under that load).\n")  # fmt: skip
    for name, r in sets.items():
        md.append(f"## {name} ({r['kind']}, seeds {r['seeds'][0]}..{r['seeds'][1]})\n")
        md.append(_table(r["scores"]))
        md.append("| seed | points | seconds | mean F1 |\n| --- | --- | --- | --- |")
        md += [f"| {s['seed']} | {s['n_points']:,} | {s['seconds']} | {s['mean_f1']:.3f} |"
               for s in r["scans"]]  # fmt: skip
        md.append("")
    if big:
        f1 = big["scores"]["mean_f1"]
        md.append(f"## {big['site']}: {big['n_points']:,} points in {big['seconds']} s "
                  f"(load {big['load_before']:.1f}), mean F1 {f1:.3f}\n")  # fmt: skip
    (RESULTS / f"{stem}.md").write_text("\n".join(md) + "\n")
    summary = ", ".join(f"{k} mean F1 {r['scores']['mean_f1']:.3f}" for k, r in sets.items())
    if big:
        summary += f"; {big['n_points']:,} points in {big['seconds']} s"
    print(f"bench_segment: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
