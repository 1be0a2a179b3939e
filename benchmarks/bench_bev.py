"""Benchmark: the bird's-eye monitor on simulated sites, and its speed.

**Units.** Each site of ``SITES`` is generated (:func:`scaffscan.synth.generate_scaffold`, one-
bay towers to 8-bay runs, 1 to 3 lifts, a stair bay on most), given its defects (the study's
unsafe classes: platforms removed with the defect injector, the stair flights removed, the
access missing), built with clutter and people, scanned (SLAM walk or TLS stations, the
simulator's scanners), placed at a yaw, and on *partial* sites cut short across a bay (the map
so far) or with a bay sheeted. The cloud, without the simulator's fields, goes to the live path
(:func:`scaffscan.bev.detect_units` on :func:`render_bev`, then :func:`judge_units`): units found
on the image alone, no inspection; then the same units through the learned stage
(:func:`scaffscan.bev.classify_units`, the shipped CNN on each lift's crop, the geometric
verdict kept as the safety check), scored apart ("+ CNN"). Each truth bay's expected verdict:
``unsafe`` where a platform was removed or (the stair bay) its stair; ``not_observed`` where the
map cuts the bay or sheeting hides it; ``safe`` otherwise. A unit is matched to the truth bay
whose centre lies within ``MATCH_DIST`` of its own.

Per class (safe, unsafe): precision over the units predicted in that class (unmatched units
count as wrong), recall over the truth bays of that class (a missed bay or a ``not_observed``
answer counts as a miss). ``unsafe_as_safe`` / ``unseen_as_safe`` count units called safe whose
truth is unsafe / not observed: the target is zero. The study's test figures stand beside.

Sites are split: ``tuned`` seeds and layouts were looked at while the thresholds and the
method of :mod:`scaffscan.bev` were set (the ``t2-`` sites were a first held-out batch: its
failures, a one-bay tower with its top deck missing called safe among them, changed the method,
so it joined the tuned set); ``held_out`` ones never were (other seeds, yaws, sizes, both
scanners).

**Speed.** ``live``: a map of 5 M points growing by 100 k points an update (the target's 100 k
points a second at one update a second): the seconds of one update (fold the new points in,
find and judge the units, draw and write bev.png and units.json), the mean and worst of the
last updates (geometric verdicts: the live path runs no CNN). ``big``: :func:`render_bev`, the
judging and the learned stage of a 10 M-point scan.

Writes ``benchmarks/results/bench_bev.json`` and ``.md`` (``--quick``: ``bench_bev_quick.*``,
three sites and 2 M / 1 M points), prints one line per site and a summary line.

    python benchmarks/bench_bev.py [--quick] [--sites NAME,...] [--no-speed]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state
from scaffscan.bev import (
    BevParams,
    classify_units,
    detect_units,
    judge_units,
    render_bev,
)
from scaffscan.geometry import RigidTransform
from scaffscan.pipeline import BevResult, LiveMap, write_bev
from scaffscan.synth import (
    build_site,
    default_stations,
    generate_scaffold,
    inject_defect,
    scan_slam,
    scan_tls,
)

RESULTS = Path(__file__).resolve().parent / "results"
MATCH_DIST = 0.5
"""A unit is a truth bay's where their centres are this close in plan, metres."""
STUDY = {
    "safe": {"precision": 0.887, "recall": 0.887},
    "unsafe": {"precision": 0.828, "recall": 0.457},
    "all": {"precision": 0.857, "recall": 0.672},
}
"""The study's test-set figures (its Table 2)."""


@dataclass(frozen=True)
class BevSite:
    """One simulated site."""

    name: str
    split: str  # "tuned" or "held_out"
    scanner: str  # "slam" or "tls"
    n_bays: int
    n_lifts: int
    seed: int
    stair: bool = True
    missing_platforms: int = 0
    drop_stair: bool = False
    cut: float | None = None
    """Keep the map only up to this fraction of the run's length (a partial map)."""
    sheeted: tuple[str, ...] = ()
    yaw_deg: float = 0.0
    resolution_deg: float | None = None
    quick: bool = False


_S, _T = 0.4, 0.1  # SLAM horizontal step and TLS angular step, degrees
SITES: tuple[BevSite, ...] = (
    # ------------------------------------------------------------------ tuned
    BevSite(
        "t-slam-3x2-plat",
        "tuned",
        "slam",
        3,
        2,
        5,
        missing_platforms=1,
        resolution_deg=_S,
        quick=True,
    ),
    BevSite("t-tls-3x2-plat", "tuned", "tls", 3, 2, 5, missing_platforms=1, resolution_deg=_T),
    BevSite("t-slam-2x2-nostair", "tuned", "slam", 2, 2, 11, drop_stair=True, resolution_deg=_S),
    BevSite("t-slam-tower", "tuned", "slam", 1, 1, 12, stair=False, resolution_deg=_S),
    BevSite("t-slam-4x2-cut", "tuned", "slam", 4, 2, 13, cut=0.6, resolution_deg=_S),
    BevSite(
        "t-tls-4x3-sheet",
        "tuned",
        "tls",
        4,
        3,
        14,
        missing_platforms=1,
        sheeted=("B2",),
        resolution_deg=_T,
    ),
    # ---------------------------------------- tuned: the first held-out batch, looked at once
    BevSite(
        "t2-slam-1x1-tower",
        "tuned",
        "slam",
        1,
        1,
        901,
        stair=False,
        yaw_deg=33.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-slam-1x2-tower-plat",
        "tuned",
        "slam",
        1,
        2,
        902,
        stair=False,
        missing_platforms=1,
        yaw_deg=-71.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-slam-5x2-plat2",
        "tuned",
        "slam",
        5,
        2,
        903,
        missing_platforms=2,
        yaw_deg=118.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-slam-8x2-run",
        "tuned",
        "slam",
        8,
        2,
        904,
        missing_platforms=2,
        yaw_deg=12.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-slam-3x3-nostair",
        "tuned",
        "slam",
        3,
        3,
        905,
        drop_stair=True,
        yaw_deg=200.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-slam-6x2-cut",
        "tuned",
        "slam",
        6,
        2,
        906,
        missing_platforms=1,
        cut=0.55,
        yaw_deg=47.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-tls-2x2-plat",
        "tuned",
        "tls",
        2,
        2,
        907,
        missing_platforms=1,
        yaw_deg=-20.0,
        resolution_deg=_T,
    ),
    BevSite(
        "t2-tls-5x2-nostair",
        "tuned",
        "tls",
        5,
        2,
        908,
        drop_stair=True,
        missing_platforms=1,
        yaw_deg=75.0,
        resolution_deg=_T,
    ),
    BevSite(
        "t2-tls-1x1-tower", "tuned", "tls", 1, 1, 909, stair=False, yaw_deg=150.0, resolution_deg=_T
    ),
    BevSite(
        "t2-tls-4x2-sheet",
        "tuned",
        "tls",
        4,
        2,
        910,
        sheeted=("B3",),
        yaw_deg=260.0,
        resolution_deg=_T,
    ),
    BevSite(
        "t2-slam-2x3-sheet",
        "tuned",
        "slam",
        2,
        3,
        911,
        missing_platforms=1,
        sheeted=("B1",),
        yaw_deg=95.0,
        resolution_deg=_S,
    ),
    BevSite(
        "t2-tls-8x1-run",
        "tuned",
        "tls",
        8,
        1,
        912,
        missing_platforms=1,
        yaw_deg=5.0,
        resolution_deg=_T,
    ),
    # ------------------------------------------------------------------ held out
    BevSite(
        "h-slam-1x1-tower",
        "held_out",
        "slam",
        1,
        1,
        1201,
        stair=False,
        yaw_deg=212.0,
        resolution_deg=_S,
        quick=True,
    ),
    BevSite(
        "h-slam-1x3-tower-plat",
        "held_out",
        "slam",
        1,
        3,
        1202,
        stair=False,
        missing_platforms=1,
        yaw_deg=-15.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-slam-2x2-nostair",
        "held_out",
        "slam",
        2,
        2,
        1203,
        drop_stair=True,
        yaw_deg=64.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-slam-4x2-plat",
        "held_out",
        "slam",
        4,
        2,
        1204,
        missing_platforms=1,
        yaw_deg=140.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-slam-7x2-plat2",
        "held_out",
        "slam",
        7,
        2,
        1205,
        missing_platforms=2,
        yaw_deg=300.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-slam-3x2-cut",
        "held_out",
        "slam",
        3,
        2,
        1206,
        cut=0.5,
        yaw_deg=23.0,
        resolution_deg=_S,
        quick=True,
    ),
    BevSite(
        "h-slam-5x3-sheet-plat",
        "held_out",
        "slam",
        5,
        3,
        1207,
        missing_platforms=1,
        sheeted=("B4",),
        yaw_deg=181.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-slam-8x1-plat",
        "held_out",
        "slam",
        8,
        1,
        1208,
        missing_platforms=1,
        yaw_deg=88.0,
        resolution_deg=_S,
    ),
    BevSite(
        "h-tls-1x2-tower-plat",
        "held_out",
        "tls",
        1,
        2,
        1209,
        stair=False,
        missing_platforms=1,
        yaw_deg=37.0,
        resolution_deg=_T,
    ),
    BevSite(
        "h-tls-3x3-nostair",
        "held_out",
        "tls",
        3,
        3,
        1210,
        drop_stair=True,
        yaw_deg=-120.0,
        resolution_deg=_T,
    ),
    BevSite(
        "h-tls-6x2-plat2-cut",
        "held_out",
        "tls",
        6,
        2,
        1211,
        missing_platforms=2,
        cut=0.7,
        yaw_deg=10.0,
        resolution_deg=_T,
    ),
    BevSite("h-tls-2x1-clean", "held_out", "tls", 2, 1, 1212, yaw_deg=250.0, resolution_deg=_T),
)
BY_NAME = {s.name: s for s in SITES}


# ---------------------------------------------------------------------------------- one site
def simulate_site(site: BevSite) -> tuple[np.ndarray, dict[str, Any]]:
    """The site's map (n, 3) in the placed frame and its truth bays: centre (2,) and the
    expected status, in the same frame."""
    gen = np.random.default_rng(site.seed)
    model = generate_scaffold(n_bays=site.n_bays, n_lifts=site.n_lifts, stair=site.stair, rng=gen)
    working = [b.id for b in model.bays if b.stair is None]
    picked = gen.choice(len(working), size=site.missing_platforms, replace=False)
    bad = set()
    for i in sorted(picked.tolist()):
        lift = int(gen.integers(1, site.n_lifts + 1))
        model = inject_defect(model, "missing_platform", bay=working[i], lift=lift, rng=gen)
        bad.add(working[i])
    if site.drop_stair:
        model = model.with_components(c for c in model if c.kind.value != "stair")
        bad |= {b.id for b in model.bays if b.stair is not None}
    built = build_site(model, clutter=True, people=True, rng=gen, sheeted_bays=site.sheeted)
    if site.scanner == "tls":
        opts = (
            {} if site.resolution_deg is None else {"angular_resolution_deg": site.resolution_deg}
        )
        cloud = scan_tls(built, stations=default_stations(built), rng=gen, **opts)
    else:
        opts = (
            {}
            if site.resolution_deg is None
            else {"horizontal_resolution_deg": site.resolution_deg}
        )
        cloud = scan_slam(built, rng=gen, **opts)
    xyz = cloud.xyz
    unseen = set(site.sheeted)
    if site.cut is not None:
        xs = np.vstack([b.corners for b in built.model.bays])[:, 0]
        x_cut = xs.min() + site.cut * (xs.max() - xs.min())
        xyz = xyz[xyz[:, 0] < x_cut]
        gone = set()
        for b in built.model.bays:
            lo, hi = b.corners[:, 0].min(), b.corners[:, 0].max()
            if hi > x_cut - 0.05:
                (gone if lo >= x_cut else unseen).add(b.id)
    else:
        gone = set()
    t = RigidTransform.from_yaw_deg(site.yaw_deg, translation=(3.0, -4.0, 0.0))
    bays = []
    for b in built.model.bays:
        if b.id in gone:
            continue
        want = "not_observed" if b.id in unseen else "unsafe" if b.id in bad else "safe"
        bays.append(
            {
                "bay": b.id,
                "centre": t.apply(b.centre[None, :])[0, :2],
                "want": want,
                "stair": b.stair is not None,
            }
        )
    return t.apply(xyz), {"bays": bays, "n_bays_all": len(built.model.bays)}


def judge_map(
    xyz: np.ndarray, params: BevParams, *, classify: bool = False
) -> tuple[Any, list[dict[str, Any]]]:
    """The units of a map found and judged on the image (and, with ``classify``, through the
    learned stage too) as ``units.json`` writes them."""
    img = render_bev(xyz, params=params)
    units = judge_units(img, detect_units(img, params=params), params=params)
    if classify:
        units = classify_units(img, units, params=params)
    return img, [u.to_dict() for u in units]


def score_site(truth: dict[str, Any], units: list[dict[str, Any]]) -> dict[str, Any]:
    """Each truth bay with the unit matched to it, and the units matched to none."""
    used: set[int] = set()
    rows = []
    for b in truth["bays"]:
        d = [np.hypot(u["x"] - b["centre"][0], u["y"] - b["centre"][1]) for u in units]
        j = int(np.argmin(d)) if d else -1
        ok = j >= 0 and d[j] < MATCH_DIST and j not in used
        if ok:
            used.add(j)
        rows.append(
            {
                "bay": b["bay"],
                "want": b["want"],
                "got": units[j]["status"] if ok else "missed",
                "reason": units[j]["reason"] if ok else "",
                "stair": b["stair"],
            }
        )
    extra = [u["status"] for i, u in enumerate(units) if i not in used]
    return {"bays": rows, "extra_units": extra}


def tally(scored: list[dict[str, Any]]) -> dict[str, Any]:
    """Per class precision and recall over many sites (see the module docstring)."""
    out: dict[str, Any] = {}
    all_tp = all_pred = all_true = 0
    for cls in ("safe", "unsafe"):
        tp = sum(r["want"] == cls and r["got"] == cls for s in scored for r in s["bays"])
        pred = sum(r["got"] == cls for s in scored for r in s["bays"])
        pred += sum(e == cls for s in scored for e in s["extra_units"])
        true = sum(r["want"] == cls for s in scored for r in s["bays"])
        out[cls] = {
            "precision": tp / pred if pred else None,
            "recall": tp / true if true else None,
            "tp": tp,
            "predicted": pred,
            "truth": true,
        }
        all_tp, all_pred, all_true = all_tp + tp, all_pred + pred, all_true + true
    out["all"] = {
        "precision": all_tp / all_pred if all_pred else None,
        "recall": all_tp / all_true if all_true else None,
    }
    rows = [r for s in scored for r in s["bays"]]
    out["unsafe_as_safe"] = sum(r["want"] == "unsafe" and r["got"] == "safe" for r in rows)
    out["unseen_as_safe"] = sum(r["want"] == "not_observed" and r["got"] == "safe" for r in rows)
    out["unseen_answered_not_observed"] = sum(
        r["want"] == "not_observed" and r["got"] == "not_observed" for r in rows
    )
    out["unseen"] = sum(r["want"] == "not_observed" for r in rows)
    out["missed_bays"] = sum(r["got"] == "missed" for r in rows)
    out["extra_units"] = sum(len(s["extra_units"]) for s in scored)
    towers = [r for s in scored if s["n_bays_all"] == 1 for r in s["bays"]]
    runs = [r for s in scored if s["n_bays_all"] > 1 for r in s["bays"]]
    out["found_towers"] = [sum(r["got"] != "missed" for r in towers), len(towers)]
    out["found_in_runs"] = [sum(r["got"] != "missed" for r in runs), len(runs)]
    return out


# ---------------------------------------------------------------------------------- speed
def _big_map(n: int, seed: int) -> np.ndarray:
    """``n`` points: an 8-bay, 3-lift SLAM scan tiled along the façade (shuffled)."""
    gen = np.random.default_rng(seed)
    model = generate_scaffold(n_bays=8, n_lifts=3, rng=gen)
    base = scan_slam(build_site(model, rng=gen), horizontal_resolution_deg=0.4, rng=gen).xyz
    reps = int(np.ceil(n / len(base)))
    width = float(np.ptp(np.vstack([b.corners for b in model.bays])[:, 0])) + 30.0
    tiles = [base + [k * width, 0.0, 0.0] for k in range(reps)]
    xyz = np.vstack(tiles)[:n]
    return xyz[gen.permutation(len(xyz))]


def speed_live(n_total: int, step: int, params: BevParams) -> dict[str, Any]:
    """The live path as ``scaffscan watch`` runs it (:class:`scaffscan.pipeline.LiveMap`):
    each update folds ``step`` new points in, finds and judges the units, writes units.json
    and hands bev.png to the background writer; ``png_s`` is the writer's time a PNG, which
    overlaps the wait for the next update."""
    xyz = _big_map(n_total, 77)
    times, png = [], []
    with tempfile.TemporaryDirectory() as out:
        live = LiveMap(out, params=params)
        for k in range(0, n_total, step):
            t0 = time.perf_counter()
            live.take_points(xyz[k : k + step])
            res = live.update()
            times.append(time.perf_counter() - t0)
            t1 = time.perf_counter()
            live.wait()
            png.append(time.perf_counter() - t1)
            time.sleep(0.05)
        live.close()
    last = np.asarray(times[-10:])
    return {
        "n_points": n_total,
        "step": step,
        "updates": len(times),
        "last_mean_s": float(last.mean()),
        "last_max_s": float(last.max()),
        "first_s": times[0],
        "png_wait_s": float(np.mean(png[-10:])),
        "n_units": len(res.units),
        "raster": list(res.image.grid.shape),
    }


def speed_big(n: int, params: BevParams) -> dict[str, Any]:
    xyz = _big_map(n, 78)
    t0 = time.perf_counter()
    img = render_bev(xyz, params=params)
    t1 = time.perf_counter()
    units = judge_units(img, detect_units(img, params=params), params=params)
    t2 = time.perf_counter()
    units = classify_units(img, units, params=params)
    t25 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        write_bev(BevResult(img, units, params), out)
    t3 = time.perf_counter()
    return {
        "n_points": n,
        "render_s": t1 - t0,
        "units_s": t2 - t1,
        "classify_s": t25 - t2,
        "write_s": t3 - t25,
        "total_s": t3 - t0,
        "n_units": len(units),
        "raster": list(img.grid.shape),
    }


# ---------------------------------------------------------------------------------- main
def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sites", help="comma-separated site names")
    ap.add_argument("--no-speed", action="store_true")
    args = ap.parse_args(argv)
    params = BevParams()
    sites = [s for s in SITES if s.quick] if args.quick else list(SITES)
    if args.sites:
        sites = [BY_NAME[n] for n in args.sites.split(",")]
    scored: dict[str, list[dict[str, Any]]] = {"tuned": [], "held_out": []}
    scored_cnn: dict[str, list[dict[str, Any]]] = {"tuned": [], "held_out": []}
    per_site = []
    for site in sites:
        t0 = time.perf_counter()
        xyz, truth = simulate_site(site)
        t1 = time.perf_counter()
        _, units = judge_map(xyz, params)
        t2 = time.perf_counter()
        _, units_cnn = judge_map(xyz, params, classify=True)
        t3 = time.perf_counter()
        s = score_site(truth, units)
        s["n_bays_all"] = truth["n_bays_all"]
        scored[site.split].append(s)
        c = score_site(truth, units_cnn)
        c["n_bays_all"] = truth["n_bays_all"]
        c["disagreements"] = sum(
            u["classifier"] is not None and u["classifier"]["status"] != u["geometric_status"]
            for u in units_cnn
        )
        scored_cnn[site.split].append(c)
        wrong = [f"{r['bay']}:{r['want']}->{r['got']}" for r in s["bays"] if r["want"] != r["got"]]
        wrong_c = [
            f"{r['bay']}:{r['want']}->{r['got']}" for r in c["bays"] if r["want"] != r["got"]
        ]
        per_site.append(
            {
                "site": asdict(site),
                "n_points": len(xyz),
                "simulate_s": t1 - t0,
                "bev_s": t2 - t1,
                "bev_cnn_s": t3 - t2,
                **s,
                "with_cnn": c,
            }
        )
        print(
            f"{site.name}: {len(xyz):,} points (simulated in {t1 - t0:.0f} s), "
            f"{len(s['bays'])} bays, bev {t2 - t1:.2f} s, "
            f"wrong {wrong or 'none'}, extra {s['extra_units'] or 'none'}; with the CNN "
            f"wrong {wrong_c or 'none'}, {c['disagreements']} disagreements",
            flush=True,
        )
    results: dict[str, Any] = {
        "benchmark": "bench_bev",
        "quick": args.quick,
        "src": src_state(),
        "params": asdict(params),
        "study": STUDY,
        "sites": per_site,
    }
    for split, rows in scored.items():
        if rows:
            results[split] = tally(rows)
            results[f"{split}_cnn"] = tally(scored_cnn[split])
            results[f"{split}_cnn"]["disagreements"] = sum(
                r["disagreements"] for r in scored_cnn[split]
            )
    if not args.no_speed:
        n_live, n_big = (2_000_000, 1_000_000) if args.quick else (5_000_000, 10_000_000)
        results["live"] = speed_live(n_live, 100_000, params)
        print(f"live: {results['live']}", flush=True)
        results["big"] = speed_big(n_big, params)
        print(f"big: {results['big']}", flush=True)
    stem = "bench_bev_quick" if (args.quick or args.sites) else "bench_bev"
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{stem}.json").write_text(json.dumps(results, indent=1, default=json_default))
    (RESULTS / f"{stem}.md").write_text(
        _markdown(results, command_line("bench_bev.py", argv or sys.argv[1:]))
    )
    parts = []
    for split in ("tuned", "held_out", "tuned_cnn", "held_out_cnn"):
        if split in results:
            r = results[split]
            parts.append(
                f"{split} safe P/R {_fmt(r['safe']['precision'])}/{_fmt(r['safe']['recall'])} "
                f"unsafe P/R {_fmt(r['unsafe']['precision'])}/{_fmt(r['unsafe']['recall'])} "
                f"unsafe->safe {r['unsafe_as_safe']} unseen->safe {r['unseen_as_safe']}"
            )
    if "live" in results:
        parts.append(
            f"live {results['live']['last_mean_s']:.3f} s/update at {results['live']['n_points']:,}"
        )
        parts.append(f"big {results['big']['total_s']:.2f} s at {results['big']['n_points']:,}")
    print("bench_bev: " + "; ".join(parts))
    return 0


def _markdown(results: dict[str, Any], command: str) -> str:
    text = report_header(
        "Bird's-eye monitor: units safe / unsafe / not observed, and speed",
        "Simulated sites (SLAM and TLS maps, one-bay towers to 8-bay runs, partial maps), units "
        "found and judged on the bird's-eye image alone (see the docstring of "
        "`benchmarks/bench_bev.py`); the study's test figures beside.",
        command=command,
    )
    text += (
        "Stages: *geometric*, units found on the image and judged from the occupancy alone; "
        "*+ CNN*, the same units through the learned stage as well (`classify_units`: the "
        "classifier can make a unit less safe, never safer).\n\n"
    )
    text += "| split | stage | class | precision | recall | study precision | study recall |\n"
    text += "| --- | --- | --- | --- | --- | --- | --- |\n"
    stages = (("geometric", ""), ("+ CNN", "_cnn"))
    for split in ("tuned", "held_out"):
        for stage, suffix in stages:
            if split + suffix not in results:
                continue
            r = results[split + suffix]
            for cls in ("safe", "unsafe", "all"):
                text += (
                    f"| {split} | {stage} | {cls} | {_fmt(r[cls]['precision'])} | "
                    f"{_fmt(r[cls]['recall'])} | {STUDY[cls]['precision']} | "
                    f"{STUDY[cls]['recall']} |\n"
                )
    text += (
        "\n| split | stage | unsafe called safe | unseen called safe | unseen answered "
        "not_observed | missed bays | extra units | towers found | run bays found | "
        "geometry/CNN disagreements |\n"
    )
    text += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    for split in ("tuned", "held_out"):
        for stage, suffix in stages:
            if split + suffix not in results:
                continue
            r = results[split + suffix]
            text += (
                f"| {split} | {stage} | {r['unsafe_as_safe']} | {r['unseen_as_safe']} | "
                f"{r['unseen_answered_not_observed']} of {r['unseen']} | {r['missed_bays']} | "
                f"{r['extra_units']} | {r['found_towers'][0]} of {r['found_towers'][1]} | "
                f"{r['found_in_runs'][0]} of {r['found_in_runs'][1]} | "
                f"{r.get('disagreements', '-')} |\n"
            )
    text += (
        "\n## Sites\n\n| site | split | points | bev s | wrong | extra units | wrong + CNN "
        "| disagreements |\n"
    )
    text += "| --- | --- | --- | --- | --- | --- | --- | --- |\n"
    for s in results["sites"]:
        wrong = ", ".join(
            f"{r['bay']} {r['want']} as {r['got']}" for r in s["bays"] if r["want"] != r["got"]
        )
        c = s["with_cnn"]
        wrong_c = ", ".join(
            f"{r['bay']} {r['want']} as {r['got']}" for r in c["bays"] if r["want"] != r["got"]
        )
        text += (
            f"| {s['site']['name']} | {s['site']['split']} | {s['n_points']:,} | "
            f"{s['bev_s']:.2f} | "
            f"{wrong or 'none'} | {', '.join(s['extra_units']) or 'none'} | "
            f"{wrong_c or 'none'} | {c['disagreements']} |\n"
        )
    if "live" in results:
        lv, bg = results["live"], results["big"]
        text += (
            f"\n## Speed\n\n- live: {lv['n_points']:,}-point map growing by {lv['step']:,} points "
            f"an update: {lv['last_mean_s']:.3f} s an update (worst {lv['last_max_s']:.3f} s) over "
            f"the last 10 updates, raster {lv['raster'][0]} x {lv['raster'][1]} (target 0.2 s); "
            f"bev.png is encoded on a background thread meanwhile (waited on for "
            f"{lv['png_wait_s']:.3f} s after each update here)\n"
            f"- big: {bg['n_points']:,} points: render {bg['render_s']:.2f} s, units "
            f"{bg['units_s']:.2f} s, CNN {bg.get('classify_s', 0.0):.2f} s, write "
            f"{bg['write_s']:.2f} s, total {bg['total_s']:.2f} s "
            "(target 10 s)\n"
        )
    return text


if __name__ == "__main__":
    sys.exit(main())
