"""Gravity benchmark: levelling on sloped and stepped ground, a leaning scaffold, a tilted cloud.

Each scene: ``generate_scaffold`` (a seed draws the layout), optionally one upright tilted
about its foot (``inject_defect("upright_out_of_plumb")``, 1 to 2.5 degrees), then the
scaffold set on sloped or stepped ground (``set_on_ground``: base jacks take up the drop, the
frame stays plumb and level), optionally leaning as a whole (``lean_scaffold``), then
``build_site``, ``scan_tls`` (0.2 degrees) and optionally the whole cloud tilted
(``placement(tilt_deg=...)``: an unlevelled cloud). The cloud (its ``label`` and ``component``
fields removed) goes to ``pipeline.inspect`` (default pack, ``--level auto``).

Scored per scene, against the simulator's truth:

- **false frame findings**: ``upright_out_of_plumb`` not at the injected upright,
  ``tilted_platform`` (no platform is tilted) and ``scaffold_lean`` where the frame is plumb
  (where the frame leans past the platform limit its decks do slope that much against gravity:
  those ``tilted_platform`` findings are counted as *consequences*, not false);
- **single lean**: the injected upright's finding (a finding whose upright's centre is within
  ``UPRIGHT_DIST`` in plan of the truth upright's), due where the lean passes the plumb limit
  and the angle tolerance (a 1.0° lean is at the default pack's 1° limit: measured, not
  reported), and the angle error of the finding, else of the detected upright there (target
  within 0.3°);
- **frame lean**: the number of ``scaffold_lean`` findings (target exactly 1) and the angle
  error;
- **tilted cloud**: the reference levelling chose (target not ``input``), its correction's error
  from the tilt, and no frame finding;
- **F1**: tube and platform F1 (``scaffscan.evaluate``, truth components the scan saw) of each
  sloped or stepped scene against its flat, plumb, levelled twin (same seed and layout; the
  scan differs: the ground, the occlusion, the injected upright); target within 0.01; the
  tube F1 of the leaning and tilted scenes against the twin is listed too. A sloped scene with
  a leaning upright is also scored against a flat twin with the same upright
  (``flat_s<seed>_upright<deg>``, ``f1_drop_max_vs_twin``): what the ground alone costs;
- **base jacks**: the reported extension's error against the truth ``jack_height`` (the upright
  matched to the base plate under it in plan).

Seeds: the *tuned* set is what levelling was developed on (seed 3 of the reproduction and
seed 5); the *held-out* set (101...) was never looked at while tuning. Each is reported apart.

Run: ``python benchmarks/bench_gravity.py [--quick] [--held-out-only | --tuned-only] [--jobs N]``;
``--quick`` runs one scene of each kind per seed set (writes ``bench_gravity_quick.json``/``.md``),
``--tuned-only`` the tuned seeds alone (``bench_gravity_tuned.json``/``.md``). Writes
``benchmarks/results/bench_gravity.json`` and ``.md`` and prints one summary line last.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _provenance import command_line, json_default, report_header, src_state
from scaffscan import pipeline
from scaffscan.evaluate import evaluate, points_per_component
from scaffscan.model import Board, ComponentKind, Report, ScaffoldModel, Tube
from scaffscan.synth import (
    build_site,
    generate_scaffold,
    inject_defect,
    lean_scaffold,
    placement,
    scan_tls,
    set_on_ground,
)

UPRIGHT_DIST = 0.3
"""A finding is at the injected upright when its upright's centre is this close in plan, m."""

TUNED = (3, 5)
HELD_OUT = (101, 102, 103, 104)
FRAME = ("upright_out_of_plumb", "tilted_platform", "scaffold_lean")
PLUMB_LIMIT = 1.0
"""The default pack's plumb limit, degrees: a lean within it and the angle tolerance is measured
(its angle scored) but no finding is due."""
PLATFORM_LIMIT = 2.0
"""The default pack's platform tilt limit, degrees: a frame leaning further tilts its decks past
it, and those ``tilted_platform`` findings are true (counted as consequences, not false)."""


@dataclass(frozen=True)
class Spec:
    """One scene: a kind, a seed and what is done to the site."""

    kind: str
    seed: int
    along: float = 0.0
    across: float = 0.0
    step: float = 0.0
    lean: float = 0.0
    lean_az: float = 90.0
    tilt: float = 0.0
    upright: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        parts = [self.kind, f"s{self.seed}"]
        for key in ("along", "across", "step", "lean", "tilt", "upright"):
            v = getattr(self, key)
            if v:
                parts.append(f"{key}{v:g}")
        return "_".join(parts)


def scenes(seed: int, quick: bool) -> list[Spec]:
    """The scenes of one seed: draws from the seed pick slopes, leans and tilts."""
    r = np.random.default_rng(1000 + seed)
    out = [
        Spec("flat", seed),
        Spec(
            "slope",
            seed,
            along=round(float(r.uniform(3, 10)) * float(r.choice([-1, 1])), 1),
            across=round(float(r.uniform(0, 6)), 1),
            upright=round(float(r.uniform(1.0, 2.5)), 2),
        ),
        Spec(
            "lean",
            seed,
            along=round(float(r.uniform(0, 5)), 1),
            lean=round(float(r.uniform(1, 3)), 2),
        ),
        Spec("tilt", seed, tilt=round(float(r.uniform(1.5, 5)), 2)),
    ]
    if not quick:
        out += [
            Spec("slope", seed, along=10.0, across=0.0),
            Spec("slope", seed, across=round(float(r.uniform(5, 10)), 1), upright=1.0),
            Spec("step", seed, along=round(float(r.uniform(0, 3)), 1), step=0.3),
            Spec("lean", seed, lean=1.0, lean_az=0.0),
        ]
    # the flat twins of the sloped scenes with a leaning upright: the same upright, level ground
    twins = sorted({s.upright for s in out if s.kind == "slope" and s.upright})
    return out + [Spec("flat", seed, upright=u) for u in twins]


def build(spec: Spec) -> tuple[ScaffoldModel, Any, str | None, float, np.ndarray]:
    """The truth (in the delivered cloud's frame), the labelled cloud, the injected upright's id,
    its tilt (degrees) and the truth's vertical in the cloud's frame (3,)."""
    r = np.random.default_rng(spec.seed)
    n_bays = int(r.integers(3, 6))
    n_lifts = int(r.integers(2, 4))
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, rng=spec.seed)
    uid, utilt = None, 0.0
    if spec.upright:
        az = float(r.uniform(0, 180))
        model = inject_defect(
            model, "upright_out_of_plumb", tilt_deg=spec.upright, azimuth_deg=az, rng=spec.seed
        )
        rec = model.metadata["defects"][-1]
        uid, utilt = rec["components"][0], float(rec["value"])
    step_x = None
    if spec.step:
        xs = [float(c.shape.centre[0]) for c in model.of_kind(ComponentKind.BASE_PLATE)]
        step_x = float(np.median(xs)) + 0.3
    model = set_on_ground(
        model,
        slope_along_deg=spec.along,
        slope_across_deg=spec.across,
        step_x=step_x,
        step_height=spec.step,
    )
    if spec.lean:
        model = lean_scaffold(model, lean_deg=spec.lean, azimuth_deg=spec.lean_az)
    site = build_site(model, rng=spec.seed)
    cloud = scan_tls(site, angular_resolution_deg=0.2, rng=spec.seed)
    up = np.array([0.0, 0.0, 1.0])
    if spec.tilt:
        t = placement(tilt_deg=spec.tilt, tilt_azimuth_deg=float(r.uniform(0, 360)))
        cloud = cloud.transformed(t)
        model = model.transformed(t)
        up = t.rotation @ up
    return model, cloud, uid, utilt, up


def _plan(model: ScaffoldModel, cid: str, up: np.ndarray) -> np.ndarray:
    """A component's centre projected across ``up`` (the truth's vertical), (3,)."""
    c = np.asarray(model[cid].shape.centre, dtype=np.float64)
    return c - (c @ up) * up


def score(
    spec: Spec,
    truth: ScaffoldModel,
    cloud: Any,
    report: Report,
    uid: str | None,
    utilt: float,
    up: np.ndarray,
) -> dict[str, Any]:
    frame = [f for f in report.findings if f.defect in FRAME]
    res: dict[str, Any] = {
        "name": spec.name,
        "kind": spec.kind,
        "seed": spec.seed,
        "upright": spec.upright,
    }
    level = report.extra.get("frame", {}).get("level", {})
    res["level"] = {k: level.get(k) for k in ("reference", "situation", "angles_deg")}
    single = None
    false: list[dict[str, Any]] = []
    consequences: list[dict[str, Any]] = []
    for f in frame:
        if f.defect == "upright_out_of_plumb" and uid is not None and f.components:
            d = float(
                np.linalg.norm(
                    _plan(report.model, f.components[0], up)[:2] - _plan(truth, uid, up)[:2]
                )
            )
            if d < UPRIGHT_DIST:
                single = f
                continue
        if f.defect == "scaffold_lean" and spec.lean:
            continue
        if f.defect == "tilted_platform" and spec.lean > PLATFORM_LIMIT:
            consequences.append({"defect": f.defect, "message": f.message})
            continue
        false.append({"defect": f.defect, "message": f.message})
    res["false_frame"] = false
    res["consequences"] = consequences
    if uid is not None:
        # the detected upright at the injected one's place, its tilt against the vertical
        # levelling chose; a finding is due only past the pack's limit and the tolerance
        t_plan = _plan(truth, uid, up)[:2]
        near = [
            c
            for c in report.model.of_kind(ComponentKind.UPRIGHT)
            if np.linalg.norm(_plan(report.model, c.id, up)[:2] - t_plan) < UPRIGHT_DIST
        ]
        longest = max(near, key=lambda c: cast(Tube, c.shape).length, default=None)
        tol = float(report.extra.get("rules", {}).get("tolerance", {}).get("angle_deg", 0.3))
        tilt = None
        if longest is not None:
            d = cast(Tube, longest.shape).direction
            tilt = float(np.degrees(np.arccos(min(1.0, abs(float(d @ up))))))
        res["single"] = {
            "truth_deg": utilt,
            "finding_due": utilt > PLUMB_LIMIT + tol,
            "found": single is not None,
            "measured_deg": tilt if single is None else single.measured,
            "error_deg": None
            if tilt is None and single is None
            else abs(float(cast(float, single.measured if single is not None else tilt)) - utilt),
        }
    if spec.lean:
        leans = [f for f in frame if f.defect == "scaffold_lean"]
        res["frame_lean"] = {
            "truth_deg": spec.lean,
            "n_findings": len(leans),
            "measured_deg": leans[0].measured if leans else None,
            "error_deg": abs(float(cast(float, leans[0].measured)) - spec.lean) if leans else None,
        }
    if spec.tilt:
        res["tilt"] = {
            "truth_deg": spec.tilt,
            "reference": level.get("reference"),
            "correction_deg": level.get("angles_deg", {}).get("correction"),
        }
    seen = points_per_component(cloud, truth)
    ev = evaluate(report.model, truth, truth_points=seen)
    res["f1"] = {"tube": ev.scores["tube"].f1, "platform": ev.scores["platform"].f1}
    res["jacks"] = _jack_errors(truth, report)
    return res


def _jack_errors(truth: ScaffoldModel, report: Report) -> dict[str, Any]:
    """The reported base-jack extensions against the truth's, matched in plan (levelled
    scenes only: the truth's frame is the report's)."""
    jacks = report.extra.get("frame", {}).get("level", {}).get("base_jacks", [])
    plates = [
        (np.asarray(cast(Board, c.shape).centre[:2]), float(c.attrs.get("jack_height", 0.0)))
        for c in truth.of_kind(ComponentKind.BASE_PLATE)
    ]
    errs = []
    for j in jacks:
        c = report.model[j["upright"]]
        tube = cast(Tube, c.shape)
        low = tube.start if tube.start[2] < tube.end[2] else tube.end
        d = [float(np.linalg.norm(p - low[:2])) for p, _ in plates]
        if d and min(d) < 0.1:
            errs.append(abs(j["extension"] - plates[int(np.argmin(d))][1]))
    return {
        "n": len(errs),
        "mean_error": float(np.mean(errs)) if errs else None,
        "max_error": float(np.max(errs)) if errs else None,
    }


def run(spec: Spec) -> dict[str, Any]:
    t0 = time.perf_counter()
    truth, cloud, uid, utilt, up = build(spec)
    bare = cloud.without_fields("label", "component")
    t1 = time.perf_counter()
    report = pipeline.inspect(bare)
    res = score(spec, truth, cloud, report, uid, utilt, up)
    res["inspect_s"] = time.perf_counter() - t1
    res["scene_s"] = t1 - t0
    print(
        f"{spec.name}: F1 tube {res['f1']['tube']:.3f} platform {res['f1']['platform']:.3f}",
        flush=True,
    )
    return res


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The targets over one seed set."""
    flat = {r["seed"]: r for r in rows if r["kind"] == "flat" and not r.get("upright")}
    twin = {(r["seed"], r.get("upright", 0.0)): r for r in rows if r["kind"] == "flat"}
    singles = [r["single"] for r in rows if "single" in r]
    leans = [r["frame_lean"] for r in rows if "frame_lean" in r]
    tilts = [r for r in rows if "tilt" in r]
    sloped = [r for r in rows if r["kind"] in ("slope", "step")]
    df1 = [
        (
            r["name"],
            r["f1"]["tube"] - flat[r["seed"]]["f1"]["tube"],
            r["f1"]["platform"] - flat[r["seed"]]["f1"]["platform"],
        )
        for r in rows
        if r["kind"] in ("slope", "step") and r["seed"] in flat
    ]
    # against the flat twin with the same leaning upright (the plain flat scene where none):
    # what the ground alone costs
    df1_twin = [
        (
            r["name"],
            r["f1"]["tube"] - twin[(r["seed"], r.get("upright", 0.0))]["f1"]["tube"],
            r["f1"]["platform"] - twin[(r["seed"], r.get("upright", 0.0))]["f1"]["platform"],
        )
        for r in rows
        if r["kind"] in ("slope", "step") and (r["seed"], r.get("upright", 0.0)) in twin
    ]
    other = [
        (r["name"], r["f1"]["tube"] - flat[r["seed"]]["f1"]["tube"])
        for r in rows
        if r["kind"] in ("lean", "tilt") and r["seed"] in flat
    ]
    jack = [
        r["jacks"]["mean_error"]
        for r in rows
        if r["jacks"]["mean_error"] is not None and r["kind"] != "tilt"
    ]
    return {
        "n_scenes": len(rows),
        "false_frame_on_plumb": sum(
            len(r["false_frame"]) for r in rows if r["kind"] in ("flat", "slope", "step", "tilt")
        ),
        "false_frame_on_lean": sum(len(r["false_frame"]) for r in rows if r["kind"] == "lean"),
        "single_found_where_due": (
            f"{sum(s['found'] for s in singles if s['finding_due'])}/"
            f"{sum(s['finding_due'] for s in singles)}"
        ),
        "single_measured": f"{sum(s['error_deg'] is not None for s in singles)}/{len(singles)}",
        "single_max_error_deg": max(
            (s["error_deg"] for s in singles if s["error_deg"] is not None), default=None
        ),
        "frame_lean_found_once": f"{sum(lf['n_findings'] == 1 for lf in leans)}/{len(leans)}",
        "frame_lean_max_error_deg": max(
            (lf["error_deg"] for lf in leans if lf["error_deg"] is not None), default=None
        ),
        "tilt_levelled": f"{sum(t['tilt']['reference'] != 'input' for t in tilts)}/{len(tilts)}",
        "tilt_max_error_deg": max(
            (
                abs(t["tilt"]["correction_deg"] - t["tilt"]["truth_deg"])
                for t in tilts
                if t["tilt"]["correction_deg"] is not None
            ),
            default=None,
        ),
        "sloped_scenes": len(sloped),
        "f1_drop_max": {
            "tube": max((-d[1] for d in df1), default=None),
            "platform": max((-d[2] for d in df1), default=None),
        },
        "f1_delta": df1,
        "f1_drop_max_vs_twin": {
            "tube": max((-d[1] for d in df1_twin), default=None),
            "platform": max((-d[2] for d in df1_twin), default=None),
        },
        "f1_delta_vs_twin": df1_twin,
        "tube_f1_delta_lean_tilt": other,
        "consequences": sum(len(r["consequences"]) for r in rows),
        "jack_mean_error_max": max(jack, default=None),
    }


def _write(
    results: dict[str, Any],
    sets: dict[str, Any],
    flat_specs: list[tuple[str, Spec]],
    done: dict[int, dict[str, Any]],
    wall: float,
    stem: str,
) -> None:
    """The JSON and markdown of the scenes done so far (``partial`` until all are)."""
    results["sets"] = {}
    for set_name in sets:
        rows = [done[i] for i, (name, _) in enumerate(flat_specs) if name == set_name and i in done]
        if rows:
            results["sets"][set_name] = {"rows": rows, "summary": summarise(rows)}
    results["wall_s"] = wall
    results["partial"] = None if len(done) == len(flat_specs) else f"{len(done)}/{len(flat_specs)}"
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(results, indent=1, default=json_default))
    md = report_header(
        "Gravity benchmark",
        "Levelling on sloped and stepped ground, a leaning scaffold and tilted clouds (see the "
        "module docstring of benchmarks/bench_gravity.py for what is scored).",
        command=command_line("bench_gravity.py", sys.argv[1:]),
    )
    if results["partial"]:
        md += (
            f"**Partial: {results['partial']} scenes** (the run was stopped; the ground's scenes "
            "ran first, the leaning and tilted ones after).\n\n"
        )
    for set_name, s in results["sets"].items():
        md += f"## {set_name} seeds\n\n| measure | value |\n| --- | --- |\n"
        for k, v in s["summary"].items():
            if k not in ("f1_delta", "f1_delta_vs_twin", "tube_f1_delta_lean_tilt"):
                md += f"| {k} | {v} |\n"
        md += (
            "\n| scene | reference | situation | false frame findings | tube F1 | platform F1 |\n"
            "| --- | --- | --- | --- | --- | --- |\n"
        )
        for r in s["rows"]:
            md += (
                f"| {r['name']} | {r['level']['reference']} | {r['level']['situation']} | "
                f"{len(r['false_frame'])} | {r['f1']['tube']:.3f} | {r['f1']['platform']:.3f} |\n"
            )
        md += "\n"
    (out / f"{stem}.md").write_text(md)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one scene of each kind per seed set")
    ap.add_argument("--held-out-only", action="store_true", help="skip the tuned seeds")
    ap.add_argument(
        "--tuned-only",
        action="store_true",
        help="only the tuned seeds (writes bench_gravity_tuned.json/.md): what tuning looks at",
    )
    ap.add_argument(
        "--jobs", type=int, default=1, help="scenes run in this many processes (default 1)"
    )
    args = ap.parse_args()
    sets = {} if args.tuned_only else {"held_out": HELD_OUT[:1] if args.quick else HELD_OUT}
    if not args.held_out_only:
        sets = {"tuned": TUNED[:1] if args.quick else TUNED, **sets}
    results: dict[str, Any] = {"src": src_state(), "sets": {}}
    t0 = time.perf_counter()
    flat_specs = [
        (name, sp) for name, seeds in sets.items() for sd in seeds for sp in scenes(sd, args.quick)
    ]
    stem = "bench_gravity_quick" if args.quick else "bench_gravity"
    if args.tuned_only:
        stem += "_tuned"
    done: dict[int, dict[str, Any]] = {}
    # the ground's scenes (flat, sloped, stepped) first; the results are written after every
    # scene, marked partial until all are in
    order = sorted(range(len(flat_specs)), key=lambda i: flat_specs[i][1].kind in ("lean", "tilt"))
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            futures = {pool.submit(run, flat_specs[i][1]): i for i in order}
            for fut in as_completed(futures):
                done[futures[fut]] = fut.result()
                _write(results, sets, flat_specs, done, time.perf_counter() - t0, stem)
    else:
        for i in order:
            done[i] = run(flat_specs[i][1])
            _write(results, sets, flat_specs, done, time.perf_counter() - t0, stem)
    for i in range(len(flat_specs)):
        set_name, r = flat_specs[i][0], done[i]
        print(
            f"{set_name} {r['name']}: {r['level']['reference']}/{r['level']['situation']}, "
            f"false {len(r['false_frame'])}, "
            + (
                f"single {r['single']['measured_deg']} vs {r['single']['truth_deg']}, "
                if "single" in r
                else ""
            )
            + (
                f"lean x{r['frame_lean']['n_findings']} "
                f"{r['frame_lean']['measured_deg']} vs {r['frame_lean']['truth_deg']}, "
                if "frame_lean" in r
                else ""
            )
            + f"F1 tube {r['f1']['tube']:.3f} platform {r['f1']['platform']:.3f}, "
            f"{r['inspect_s']:.1f} s",
            flush=True,
        )
    parts = []
    for set_name, s in results["sets"].items():
        m = s["summary"]
        parts.append(
            f"{set_name}: {m['n_scenes']} scenes, false frame findings {m['false_frame_on_plumb']}"
            f"+{m['false_frame_on_lean']}, single lean found {m['single_found_where_due']} "
            f"measured {m['single_measured']} (max err "
            f"{m['single_max_error_deg']}), frame lean once {m['frame_lean_found_once']}, tilt "
            f"levelled {m['tilt_levelled']}, F1 drop tube {m['f1_drop_max']['tube']} platform "
            f"{m['f1_drop_max']['platform']} (vs the twin with the same upright: tube "
            f"{m['f1_drop_max_vs_twin']['tube']} platform {m['f1_drop_max_vs_twin']['platform']})"
        )
    print("bench_gravity: " + "; ".join(parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
