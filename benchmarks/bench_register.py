"""Benchmark: station scans registered with no initial pose, against the simulator's truth.

Each survey is a simulated scaffold (3 to 7 bays, 2 to 4 lifts, clutter and people) scanned
from 3 to 12 stations (:func:`scaffscan.synth.scan_survey`: the stations of the plan
``front+ends+lifts`` and more in front, each scan in its scanner's frame with a random heading,
a residual tilt up to 0.01° and its origin at the scanner). The scans alone go to
:func:`scaffscan.register.register_stations`; each station's pose is compared with the truth in
the reference station's frame: the error of the scanner's position (mm) and the angle of the
rotation error (degrees). Target: every station within 5 mm and 0.05°.

The speed case: 10 stations, each scanned at the angular step that gives it about 2M points,
registered in one call (the points in memory; reading the files is not timed). Target: <= 60 s.
The machine's load (``os.getloadavg``) is recorded beside every time: on a shared machine the
times are not the figures of a quiet one.

TUNED surveys are those the registration was developed on; HELD-OUT surveys are drawn from
their own seeds and were not looked at while tuning. Writes
``benchmarks/results/bench_register.json`` and ``.md``, a line per survey and one summary
line; exit code 0 when every held-out station is within the target.

    python benchmarks/bench_register.py [--quick] [--set {all,tuned,held_out}] [--no-speed]
                                        [--resolution DEG]

``--quick``: two tuned and two held-out surveys at 0.25°, no speed case.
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
from scaffscan.register import register_stations
from scaffscan.synth import build_site, generate_scaffold, scan_survey, survey_stations

RESULTS = Path(__file__).resolve().parent / "results"
TARGET_MM = 5.0
TARGET_DEG = 0.05
TARGET_SPEED_S = 60.0
TUNED = ((1, 5), (2, 8), (5, 3), (13, 9), (14, 12))
"""(seed, stations) of the surveys tuned on."""
HELD_OUT = ((1001, 3), (1002, 5), (1003, 7), (1004, 12), (1005, 4), (1006, 9), (1007, 11))
"""(seed, stations) never looked at while tuning."""
SPEED = (2024, 10, 2_000_000)
"""Seed, stations and points a station of the speed case."""


def _site(seed: int) -> tuple[Any, np.random.Generator]:
    rng = np.random.default_rng(seed)
    model = generate_scaffold(
        n_bays=int(rng.integers(3, 8)), n_lifts=int(rng.integers(2, 5)), rng=rng
    )
    return build_site(model, rng=rng), rng


def run_survey(seed: int, n_stations: int, resolution_deg: float) -> dict[str, Any]:
    """Simulate, register and score one survey."""
    site, rng = _site(seed)
    survey = scan_survey(
        site, n_stations=n_stations, angular_resolution_deg=resolution_deg, rng=rng
    )
    t0 = time.perf_counter()
    reg = register_stations(list(survey.scans))
    seconds = time.perf_counter() - t0
    truth = survey.relative_poses(reg.reference)
    stations = []
    for i, (pose, true) in enumerate(zip(reg.poses, truth, strict=True)):
        if pose is None:
            stations.append({"station": i, "placed": False})
            continue
        err = pose.inverse() @ true
        stations.append(
            {
                "station": i,
                "placed": True,
                "points": len(survey.scans[i]),
                "error_mm": 1000 * float(np.linalg.norm(pose.translation - true.translation)),
                "error_deg": err.angle_deg,
            }
        )
    placed = [s for s in stations if s["placed"]]
    best_pair = [
        max((p.overlap for p in reg.pairs if i in (p.a, p.b)), default=0.0)
        for i in range(n_stations)
    ]
    return {
        "seed": seed,
        "n_stations": n_stations,
        "n_bays": len({b.id for b in site.model.bays}),
        "points": int(sum(len(s) for s in survey.scans)),
        "seconds": seconds,
        "load": os.getloadavg()[0],
        "n_placed": len(placed),
        "max_error_mm": max((s["error_mm"] for s in placed), default=float("nan")),
        "max_error_deg": max((s["error_deg"] for s in placed), default=float("nan")),
        "within": sum(s["error_mm"] <= TARGET_MM and s["error_deg"] <= TARGET_DEG for s in placed),
        "min_best_overlap": min(best_pair),
        "pairs_used": sum(p.used for p in reg.pairs),
        "pairs": [p.to_dict() for p in reg.pairs],
        "stations": stations,
    }


def run_speed() -> dict[str, Any]:
    """The speed case: 10 stations of about 2M points each."""
    seed, n, target = SPEED
    site, rng = _site(seed)
    heads = survey_stations(site, n, rng=rng)
    probe = scan_survey(site, stations=heads, angular_resolution_deg=0.5, rng=0)
    steps = [0.5 * np.sqrt(len(s) / target) for s in probe.scans]
    survey = scan_survey(site, stations=heads, angular_resolution_deg=steps, rng=rng)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    reg = register_stations(list(survey.scans))
    seconds = time.perf_counter() - t0
    truth = survey.relative_poses(reg.reference)
    errs = [
        (1000 * float(np.linalg.norm(p.translation - t.translation)), (p.inverse() @ t).angle_deg)
        for p, t in zip(reg.poses, truth, strict=True)
        if p is not None
    ]
    return {
        "seed": seed,
        "n_stations": n,
        "points": [len(s) for s in survey.scans],
        "seconds": seconds,
        "load_before": load0,
        "load_after": os.getloadavg()[0],
        "cores": os.cpu_count(),
        "n_placed": len(errs),
        "max_error_mm": max(e[0] for e in errs) if errs else None,
        "max_error_deg": max(e[1] for e in errs) if errs else None,
    }


def _line(name: str, r: dict[str, Any]) -> str:
    return (
        f"[{name}] seed {r['seed']}: {r['n_stations']} stations ({r['points'] / 1e6:.1f}M points),"
        f" placed {r['n_placed']}, within target {r['within']}, worst {r['max_error_mm']:.2f} mm"
        f" {r['max_error_deg']:.4f} deg, least best-pair overlap {100 * r['min_best_overlap']:.0f}"
        f" %, {r['seconds']:.1f} s (load {r['load']:.1f})"
    )


def markdown(result: dict[str, Any]) -> str:
    out = ["| set | seed | stations | points | placed | within 5 mm, 0.05° | worst mm | "
           "worst deg | least best-pair overlap | pairs used | s | load |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for name, recs in result["surveys"].items():
        for r in recs:
            out.append(
                f"| {name} | {r['seed']} | {r['n_stations']} | {r['points'] / 1e6:.1f}M | "
                f"{r['n_placed']} | {r['within']} | {r['max_error_mm']:.2f} | "
                f"{r['max_error_deg']:.4f} | {100 * r['min_best_overlap']:.0f} % | "
                f"{r['pairs_used']} of {len(r['pairs'])} | {r['seconds']:.1f} | {r['load']:.1f} |"
            )
    out.append("")
    for name, s in result["summary"].items():
        out.append(
            f"- {name}: {s['within']} of {s['stations']} stations within 5 mm and 0.05° "
            f"({s['placed']} placed); worst {s['max_error_mm']:.2f} mm, "
            f"{s['max_error_deg']:.4f}°"
        )
    sp = result.get("speed")
    if sp:
        out.append(
            f"- speed: {sp['n_stations']} stations of {min(sp['points']) / 1e6:.2f}M to "
            f"{max(sp['points']) / 1e6:.2f}M points registered in {sp['seconds']:.1f} s on "
            f"{sp['cores']} cores, load average {sp['load_before']:.1f} before and "
            f"{sp['load_after']:.1f} after (target <= {TARGET_SPEED_S:.0f} s on a quiet "
            f"machine); {sp['n_placed']} placed, worst {sp['max_error_mm']:.2f} mm "
            f"{sp['max_error_deg']:.4f}°"
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 tuned + 2 held-out at 0.25°")
    ap.add_argument("--set", choices=("all", "tuned", "held_out", "speed"), default="all")
    ap.add_argument("--no-speed", action="store_true", help="leave out the speed case")
    ap.add_argument("--resolution", type=float, default=None, help="TLS step, degrees")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    res = args.resolution or (0.25 if args.quick else 0.2)
    sets = {"tuned": TUNED, "held_out": HELD_OUT}
    if args.quick:
        sets = {"tuned": TUNED[:2], "held_out": HELD_OUT[:2]}
    chosen = {n: v for n, v in sets.items() if args.set in (n, "all")}  # "speed": none
    surveys: dict[str, list[dict[str, Any]]] = {}
    for name, specs in chosen.items():
        surveys[name] = []
        for seed, n in specs:
            rec = run_survey(seed, n, res)
            surveys[name].append(rec)
            print(_line(name, rec), flush=True)
    summary = {}
    for name, recs in surveys.items():
        placed = [s for r in recs for s in r["stations"] if s["placed"]]
        summary[name] = {
            "stations": sum(r["n_stations"] for r in recs),
            "placed": len(placed),
            "within": sum(r["within"] for r in recs),
            "max_error_mm": max(s["error_mm"] for s in placed),
            "max_error_deg": max(s["error_deg"] for s in placed),
        }
    speed = None if (args.quick or args.no_speed) else run_speed()
    if speed:
        print(f"[speed] {speed}", flush=True)
    h = summary.get("held_out")
    met = h is not None and h["within"] == h["stations"]
    result = {
        "benchmark": "bench_register",
        "quick": args.quick,
        "resolution_deg": res,
        "targets": {"error_mm": TARGET_MM, "error_deg": TARGET_DEG, "seconds": TARGET_SPEED_S},
        "met": met,
        "summary": summary,
        "speed": speed,
        "surveys": surveys,
        "source": src_state(),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_register" + ("_quick" if args.quick else "")
    stem += "" if args.set == "all" else f"_{args.set}"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2, default=json_default) + "\n")
    header = report_header(
        "Registration of station scans",
        (
            "Simulated TLS surveys of 3 to 12 stations, each scan in its scanner's frame "
            "(random heading, residual tilt up to 0.01°, origin at the scanner), registered "
            "with no initial pose; each station's error against the truth in the reference "
            f"station's frame. TLS step {res}°, range noise 2 mm."
        ),
        command=command_line("bench_register.py", sys.argv[1:] if argv is None else argv),
    )
    (out / f"{stem}.md").write_text(header + markdown(result))
    line = "; ".join(
        f"{name} {s['within']}/{s['stations']} within target, worst {s['max_error_mm']:.2f} mm "
        f"{s['max_error_deg']:.4f} deg"
        for name, s in summary.items()
    )
    if speed:
        line += f"; speed {speed['seconds']:.1f} s (load {speed['load_before']:.1f})"
    print(f"bench_register: {line}; {'met' if met else 'NOT met (or no held-out set)'}")
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
