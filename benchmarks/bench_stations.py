"""Benchmark: decks and toe-boards on terrestrial scans with stations standing on the decks.

Each site is one call of :func:`scaffscan.pipeline.simulate` with a scanning plan that puts a
station on every working lift (``front+lifts`` or ``front+ends+lifts``: each head 1.5 m above
its deck, blind in a cone of 30° half-angle below it, so each leaves a round hole about 1.7 m
across in its deck and the toe-board beside it), bays of the system's lengths (1.57 to 3.07 m,
so a blind spot may fall mid-bay, straddle a transom or cover most of a short bay), with
clutter and people, some without a stair, some with a toe-board or a deck taken away. The
cloud (less the simulator's ``label`` and ``component`` fields) and the stations are handed to
``scaffscan.pipeline.inspect``; the as-built model is scored with ``scaffscan.evaluate``
against the truth (truth components with fewer than 20 scan points left out).

Reported, pooled over the sites of each set:

* platform and toe-board precision, recall and F1 (targets: F1 >= 0.98 and >= 0.97 on the
  held-out set);
* ``invented``: platforms, toe-boards and stairs reported more than 0.3 m from every truth
  component of their kind (target 0 over every site);
* with ``--baseline``, the same scans inspected without their stations: ``inferred`` (the
  cloud keeps its ``station`` field, so the stations that stood on a lift are inferred from
  their own points) and ``none`` (no ``station`` field either: nothing tells the blind spots).

TUNED sites are those the blind-spot handling was developed on; HELD-OUT sites are drawn from
their own seeds (layout, bay lengths, lifts, plan and defects drawn by the seed) and were never
looked at while tuning. Writes ``benchmarks/results/bench_stations.json`` and ``.md``, prints a
line per site and one summary line; exit code 0 when every target is met on the held-out set,
1 otherwise.

    python benchmarks/bench_stations.py [--quick] [--baseline] [--set {all,tuned,seen,held_out}]
                                        [--resolution DEG]

``--quick``: three held-out and two tuned sites at 0.2°, in this process (a few minutes on a
loaded 2-core machine); the full run: 10 held-out, 7 tuned and 10 seen sites (see ``SEEN``) at
0.15°.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state
from scaffscan.evaluate import evaluate, points_per_component
from scaffscan.model import ScaffoldModel

RESULTS = Path(__file__).resolve().parent / "results"
HIDDEN_FIELDS = ("label", "component")
KINDS = ("platform", "toe_board", "stair")
TARGETS = {"platform": 0.98, "toe_board": 0.97}
INVENTED_DISTANCE = 0.3
"""A detection farther than this from every truth component of its kind is invented, metres."""
SIZES = (1.57, 2.07, 2.57, 3.07)


@dataclass(frozen=True)
class StationSite:
    """One simulated site: a layout, a scanning plan with stations on the lifts, a seed."""

    name: str
    bay_length: tuple[float, ...]
    n_lifts: int
    plan: str
    seed: int
    stair: bool = True
    defects: tuple[str, ...] = ()
    held_out: bool = False

    def simulate(self, resolution_deg: float) -> Any:
        from scaffscan.pipeline import simulate

        return simulate(
            n_bays=len(self.bay_length),
            n_lifts=self.n_lifts,
            bay_length=list(self.bay_length),
            scan_plan=self.plan,
            stair=self.stair,
            defects=self.defects,
            resolution_deg=resolution_deg,
            rng=self.seed,
        )


TUNED: tuple[StationSite, ...] = (
    StationSite(name="t-straddle", bay_length=(2.07, 2.07, 2.07), n_lifts=2,
                plan="front+lifts", seed=11),
    StationSite(name="t-short-bay", bay_length=(3.07, 1.57, 2.07), n_lifts=2,
                plan="front+lifts", seed=6),
    StationSite(name="t-ends-3lift", bay_length=(1.57, 2.07, 2.57), n_lifts=3,
                plan="front+ends+lifts", seed=12),
    StationSite(name="t-two-short", bay_length=(2.57, 1.57, 1.57, 2.07), n_lifts=2,
                plan="front+lifts", seed=13),
    StationSite(name="t-nostair", bay_length=(3.07, 2.07), n_lifts=2,
                plan="front+ends+lifts", seed=14, stair=False),
    StationSite(name="t-no-toe", bay_length=(2.07, 1.57, 2.07), n_lifts=3,
                plan="front+lifts", seed=15, defects=("missing_toe_board",)),
    StationSite(name="t-no-deck", bay_length=(1.57, 2.57, 2.07, 2.07, 1.57), n_lifts=2,
                plan="front+lifts", seed=16, defects=("missing_platform",)),
)  # fmt: skip
"""The sites the blind-spot handling was developed on."""


def held_out_site(seed: int) -> StationSite:
    """A held-out site, its layout drawn from ``seed`` alone (never looked at while tuning)."""
    gen = np.random.default_rng(seed)
    n_bays = int(gen.integers(2, 6))
    lengths = tuple(float(gen.choice(SIZES)) for _ in range(n_bays))
    stair = bool(gen.random() < 0.6)
    defects: tuple[str, ...] = ()
    pick = gen.random()
    if pick < 0.25:
        defects = ("missing_toe_board",)
    elif pick < 0.4:
        defects = ("missing_platform",)
    return StationSite(
        name=f"h-{seed}",
        bay_length=lengths,
        n_lifts=int(gen.integers(1, 4)),
        plan=str(gen.choice(["front+lifts", "front+ends+lifts"])),
        seed=seed,
        stair=stair,
        defects=defects,
        held_out=True,
    )


SEEN: tuple[StationSite, ...] = tuple(held_out_site(s) for s in range(9101, 9111))
"""Ten sites drawn as the held-out ones, seeds 9101 to 9110, that were held out for the first
run: its one failure (a deck reported with no point in a stair bay beside a station, h-9105)
made the station's evidence of a deck need points on the lift's level and the head well inside
the bay (``PlatformParams.station_min_points``, ``station_inset``). Seen since, so no longer
held out; reported on their own."""

HELD_OUT: tuple[StationSite, ...] = tuple(held_out_site(s) for s in range(9111, 9121))
"""Ten held-out sites, seeds 9111 to 9120, never looked at while tuning."""


def _distance_to_board(p: np.ndarray, corners: np.ndarray) -> float:
    """Distance from point ``p`` (3,) to the rectangle ``corners`` (4, 3), metres."""
    c0 = corners[0]
    u, v = corners[1] - c0, corners[3] - c0
    s = float(np.clip((p - c0) @ u / (u @ u), 0.0, 1.0))
    t = float(np.clip((p - c0) @ v / (v @ v), 0.0, 1.0))
    return float(np.linalg.norm(p - (c0 + s * u + t * v)))


def invented(model: ScaffoldModel, truth: ScaffoldModel) -> list[dict[str, Any]]:
    """The platforms, toe-boards and stairs farther than ``INVENTED_DISTANCE`` from every truth
    component of their kind (a board's rectangle, a stair's footprint)."""
    out = []
    for c in model.components:
        if c.kind.value not in KINDS:
            continue
        mine = [t for t in truth.components if t.kind == c.kind]
        centre = np.asarray(c.shape.corners, dtype=np.float64).mean(axis=0)  # type: ignore[union-attr]
        near = [
            _distance_to_board(centre, np.asarray(t.shape.corners, dtype=np.float64))  # type: ignore[union-attr]
            for t in mine
        ]
        if not near or min(near) > INVENTED_DISTANCE:
            out.append({"id": c.id, "kind": c.kind.value, "bay": c.bay, "lift": c.lift,
                        "n_points": c.n_points})  # fmt: skip
    return out


def run_site(site: StationSite, *, resolution_deg: float, baseline: bool) -> dict[str, Any]:
    """Simulate, inspect with (and, with ``baseline``, without) the stations, score."""
    from scaffscan.pipeline import inspect

    t0 = time.perf_counter()
    scan = site.simulate(resolution_deg)
    sim_s = time.perf_counter() - t0
    counts = points_per_component(scan.cloud, scan.truth)
    cloud = scan.cloud.without_fields(*(f for f in HIDDEN_FIELDS if f in scan.cloud))
    heads = scan.truth.metadata["stations"]
    rec: dict[str, Any] = {"site": asdict(site), "points": len(cloud), "simulate_s": sim_s,
                           "n_stations": len(heads)}  # fmt: skip
    bare = cloud.without_fields("station")
    runs = [("with", cloud, heads)]
    if baseline:
        runs += [("inferred", cloud, None), ("none", bare, None)]
    for key, given, stations in runs:
        t0 = time.perf_counter()
        report = inspect(given, stations=stations)
        secs = time.perf_counter() - t0
        ev = evaluate(report.model, scan.truth, truth_points=counts, min_points=20).to_dict()
        rec[key] = {
            "inspect_s": secs,
            "scores": {k: {m: ev["scores"][k][m] for m in ("tp", "fp", "fn")} for k in KINDS},
            "invented": invented(report.model, scan.truth),
            "notes": list(report.extra.get("notes", [])),
        }
    return rec


def pool(records: list[dict[str, Any]], key: str) -> dict[str, Any]:
    """Counts summed over the sites, then precision, recall, F1; and the invented count."""
    out: dict[str, Any] = {}
    for k in KINDS:
        tp = sum(r[key]["scores"][k]["tp"] for r in records if key in r)
        fp = sum(r[key]["scores"][k]["fp"] for r in records if key in r)
        fn = sum(r[key]["scores"][k]["fn"] for r in records if key in r)
        out[k] = {
            "tp": tp,
            "fp": fp,
            "fn": fn,
            "precision": tp / (tp + fp) if tp + fp else None,
            "recall": tp / (tp + fn) if tp + fn else None,
            "f1": 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None,
        }
    out["invented"] = sum(len(r[key]["invented"]) for r in records if key in r)
    return out


def _f(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3f}"


def site_line(rec: dict[str, Any]) -> str:
    w = rec["with"]
    s = w["scores"]

    def f1(k: str) -> str:
        tp, fp, fn = s[k]["tp"], s[k]["fp"], s[k]["fn"]
        return _f(2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None)

    line = (
        f"{rec['site']['name']:<14} {rec['points'] / 1e6:5.2f} Mpts {rec['n_stations']} stations "
        f"plat {f1('platform')} toe {f1('toe_board')} invented {len(w['invented'])} "
        f"inspect {w['inspect_s']:.1f}s"
    )
    for key in ("inferred", "none"):
        if key in rec:
            b = rec[key]["scores"]
            tp, fp, fn = b["platform"]["tp"], b["platform"]["fp"], b["platform"]["fn"]
            tp2, fp2, fn2 = b["toe_board"]["tp"], b["toe_board"]["fp"], b["toe_board"]["fn"]
            line += (
                f" | {key}: plat {_f(2 * tp / (2 * tp + fp + fn) if tp + fp + fn else None)}"
                f" toe {_f(2 * tp2 / (2 * tp2 + fp2 + fn2) if tp2 + fp2 + fn2 else None)}"
                f" inv {len(rec[key]['invented'])}"
            )
    return line


def markdown(result: dict[str, Any]) -> str:
    rows = ["| set | stations | sites | platform F1 | toe-board F1 | stair F1 | invented |",
            "| --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    said = {"with": "given", "inferred": "inferred from the cloud", "none": "unknown"}
    for name, sets in result["pooled"].items():
        for key, p in sets.items():
            rows.append(
                f"| {name} | {said[key]} | {result['n_sites'][name]} | "
                f"{_f(p['platform']['f1'])} | {_f(p['toe_board']['f1'])} | "
                f"{_f(p['stair']['f1'])} | {p['invented']} |"
            )
    rows.append("")
    rows.append(
        f"Targets (held-out, stations given): platform F1 >= {TARGETS['platform']}, toe-board "
        f"F1 >= {TARGETS['toe_board']}; invented components 0 over every site. "
        f"Met: {'yes' if result['met'] else 'no'}."
    )
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 tuned + 3 held-out sites at 0.2°")
    ap.add_argument("--baseline", action="store_true", help="also inspect without the stations")
    ap.add_argument("--resolution", type=float, default=None, help="TLS step, degrees")
    ap.add_argument(
        "--set", choices=("all", "tuned", "seen", "held_out"), default="all", help="which sites"
    )
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    res = args.resolution or (0.2 if args.quick else 0.15)
    sets = {"held_out": HELD_OUT, "tuned": TUNED, "seen": SEEN}
    if args.quick:
        sets = {"held_out": HELD_OUT[:3], "tuned": TUNED[:2]}
    chosen = [(n, x) for n, x in sets.items() if args.set in (n, "all")]
    records: dict[str, list[dict[str, Any]]] = {n: [] for n, _ in chosen}
    for name, sites in chosen:
        for site in sites:
            rec = run_site(site, resolution_deg=res, baseline=args.baseline)
            records[name].append(rec)
            print(f"[{name}] {site_line(rec)}", flush=True)
    keys = ("with", "inferred", "none") if args.baseline else ("with",)
    pooled = {name: {k: pool(recs, k) for k in keys} for name, recs in records.items()}
    h = pooled.get("held_out", pooled.get("tuned", {}))["with"]
    total_invented = sum(p["with"]["invented"] for p in pooled.values())
    met = (
        "held_out" in pooled
        and (h["platform"]["f1"] or 0.0) >= TARGETS["platform"]
        and (h["toe_board"]["f1"] or 0.0) >= TARGETS["toe_board"]
        and total_invented == 0
    )
    result = {
        "benchmark": "bench_stations",
        "quick": args.quick,
        "resolution_deg": res,
        "targets": {**TARGETS, "invented": 0},
        "met": met,
        "n_sites": {k: len(v) for k, v in records.items()},
        "pooled": pooled,
        "sites": records,
        "source": src_state(),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_stations" + ("_quick" if args.quick else "")
    stem += "" if args.set == "all" else f"_{args.set}"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2, default=json_default) + "\n")
    header = report_header(
        "Stations standing on the decks",
        (
            "Terrestrial scans with a station on every working lift (blind cone of 30° "
            "half-angle below each head), bays of 1.57 to 3.07 m, clutter and people, some "
            "without a stair or with a toe-board or deck taken away; inspected with the "
            f"stations given, scored against the truth. TLS step {res}°."
        ),
        command=command_line("bench_stations.py", sys.argv[1:] if argv is None else argv),
    )
    (out / f"{stem}.md").write_text(header + markdown(result))
    line = ", ".join(
        f"{name} platform F1 {_f(p['with']['platform']['f1'])} toe-board F1 "
        f"{_f(p['with']['toe_board']['f1'])}"
        for name, p in pooled.items()
    )
    print(
        f"bench_stations: {line}; invented {total_invented}; targets "
        f"{'met' if met else 'NOT met (or no held-out set run)'}"
    )
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
