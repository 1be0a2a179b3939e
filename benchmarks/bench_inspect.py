"""Benchmark: inspect every site of the suite and score the as-built model against the truth.

For each site of ``benchmarks/sites.py``: simulate it (in a child process), hand the cloud, with
the simulator's ``label`` and ``component`` fields removed, to ``scaffscan.pipeline.inspect`` in
a fresh child process (so time and peak memory are that site's alone: the peak includes the
interpreter and the loaded cloud, as a user's run would), and evaluate the as-built model with
``scaffscan.evaluate.evaluate`` against the truth, leaving out truth components with fewer than
``--min-points`` scan points (no station saw them; how many is reported). Scores are pooled per
scanner (tls / slam): counts summed over sites, then precision, recall and F1.

Writes ``benchmarks/results/bench_inspect.json`` (per site and pooled, with the targets) and
``benchmarks/results/bench_inspect.md`` (the README table), prints one line per site and one
summary line. Exit code 0 when every target is met, 1 when one is missed, 2 when there is no
``scaffscan.pipeline.inspect`` to run.

    python benchmarks/bench_inspect.py [--quick] [--sites NAME,...] [--fake] [--in-process]

``--fake`` checks the harness without a detector: the "as-built model" is the truth perturbed
with a seeded rng (a few mm of axis error, a few components dropped, a false tube, a role and a
step count changed).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import platform
import resource
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, report_header
from scaffscan.cloud import PointCloud
from scaffscan.evaluate import SCORE_KEYS, evaluate, points_per_component
from scaffscan.model import Component, Report, ScaffoldModel, Stair, Tube
from sites import BY_NAME, SITES, SiteSpec

RESULTS = Path(__file__).resolve().parent / "results"
HIDDEN_FIELDS = ("label", "component")
"""Simulator truth fields the detector must not see."""

# the F1 targets per scanner, over the pooled counts
F1_TARGETS: dict[str, dict[str, float]] = {
    "tls": {
        "upright": 0.99,
        "horizontal": 0.98,
        "brace": 0.95,
        "platform": 0.98,
        "toe_board": 0.97,
    },
    "slam": {
        "upright": 0.95,
        "horizontal": 0.95,
        "brace": 0.95,
        "platform": 0.95,
        "toe_board": 0.95,
    },
}
ROLE_TARGET = 0.98
STEPS_TARGET = 0.95
# TLS mean geometric errors, metres: (errors key, quantity) -> limit
TLS_ERROR_TARGETS: dict[tuple[str, str], float] = {
    ("tube", "position"): 0.010,
    ("tube", "diameter"): 0.003,
    ("tube", "length"): 0.030,
}
BIG_SECONDS = 60.0
BIG_GB = 6.0
_F1_LABEL = {"upright": "up", "horizontal": "hor", "brace": "brace", "platform": "plat",
             "toe_board": "toe"}  # fmt: skip


class NoInspect(RuntimeError):
    """``scaffscan.pipeline.inspect`` is not there yet."""


def resolve_inspect() -> Callable[[PointCloud], Any]:
    import scaffscan.pipeline as pipeline

    fn = getattr(pipeline, "inspect", None)
    if fn is None:
        raise NoInspect(
            "scaffscan.pipeline.inspect is not available yet (the detector is not wired into the "
            "pipeline); run with --fake to check the harness alone"
        )
    return fn  # type: ignore[no-any-return]


# ---------------------------------------------------------------- the fake detector


def fake_inspect(cloud: PointCloud, truth: ScaffoldModel, *, rng: int = 0) -> ScaffoldModel:
    """The truth, perturbed: what a good but imperfect detector might return.

    Tubes move 3 mm perpendicular to their axis and lose 1 cm at each end; every 40th component
    is dropped; every 50th tube gets the wrong role (ledger, or guardrail for a ledger); one
    false ledger floats 3 m out; the first stair gets one tread more.
    """
    gen = np.random.default_rng(rng)
    out: list[Component] = []
    n_tube = 0
    stair_done = False
    for i, c in enumerate(truth.components):
        if i % 40 == 39:
            continue
        shape = c.shape
        if isinstance(shape, Tube):
            n_tube += 1
            d = shape.direction
            v = gen.normal(size=3)
            v -= (v @ d) * d
            shift = 0.003 * v / np.linalg.norm(v)
            trim = 0.01 * d if shape.length > 0.1 else 0.0 * d
            shape = replace(shape, start=shape.start + shift + trim, end=shape.end + shift - trim)
            if n_tube % 50 == 0:
                kind = "guardrail" if c.kind.value == "ledger" else "ledger"
            else:
                kind = c.kind
            c = replace(c, kind=kind, shape=shape)
        elif isinstance(shape, Stair) and not stair_done:
            c = replace(c, shape=replace(shape, n_steps=shape.n_steps + 1))
            stair_done = True
        out.append(replace(c, id="a" + c.id))
    centre = truth.components[0].centre if len(truth) else np.zeros(3)
    out.append(Component("false1", "ledger", Tube(centre + [0, 3, 1], centre + [2, 3, 1])))
    return ScaffoldModel(tuple(out), source="as_built")


# ---------------------------------------------------------------- child processes


def _peak_rss_gb() -> float:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024**3 if sys.platform == "darwin" else 1024**2)


def _simulate_to(spec: dict[str, Any], folder: str) -> None:
    """Child 1: simulate, keep the truth fields' counts, write the cloud and the truth."""
    site = SiteSpec.from_dict(spec)
    t0 = time.perf_counter()
    scan = site.simulate()
    seconds = time.perf_counter() - t0
    counts = points_per_component(scan.cloud, scan.truth)
    cloud = scan.cloud.without_fields(*(f for f in HIDDEN_FIELDS if f in scan.cloud))
    d = Path(folder)
    np.savez(d / "cloud.npz", xyz=cloud.xyz, **dict(cloud.fields))
    (d / "truth.json").write_text(json.dumps(Report(model=scan.truth).to_dict()))
    meta = {"simulate_seconds": seconds, "points": len(cloud), "truth_points": counts}
    (d / "simulated.json").write_text(json.dumps(meta))


def _load_cloud(folder: Path) -> PointCloud:
    with np.load(folder / "cloud.npz") as z:
        arrays = {k: z[k] for k in z.files}
    xyz = arrays.pop("xyz")
    return PointCloud(xyz, fields=arrays, copy=False)


def _inspect_in(folder: str, fake: bool, min_points: int) -> None:
    """Child 2: load the cloud, inspect it (timed), evaluate against the truth."""
    d = Path(folder)
    try:
        cloud = _load_cloud(d)
        truth = Report.from_dict(json.loads((d / "truth.json").read_text())).model
        sim = json.loads((d / "simulated.json").read_text())
        base_gb = _peak_rss_gb()
        t0 = time.perf_counter()
        if fake:
            result: Any = fake_inspect(cloud, truth)
        else:
            result = resolve_inspect()(cloud)
        seconds = time.perf_counter() - t0
        peak_gb = _peak_rss_gb()
        model = result.model if hasattr(result, "model") else result
        ev = evaluate(model, truth, truth_points=sim["truth_points"], min_points=min_points)
        doc = {
            "ok": True,
            "points": sim["points"],
            "simulate_seconds": sim["simulate_seconds"],
            "inspect_seconds": seconds,
            "peak_rss_gb": peak_gb,
            "rss_before_inspect_gb": base_gb,
            "evaluation": ev.to_dict(),
        }
    except Exception as exc:
        doc = {
            "ok": False,
            "error": f"{type(exc).__name__}: {exc}",
            "trace": traceback.format_exc(),
        }
    (d / "result.json").write_text(json.dumps(doc))


def _run_child(target: Callable[..., None], *args: Any) -> int:
    ctx = mp.get_context("spawn")
    p = ctx.Process(target=target, args=args)
    p.start()
    p.join()
    return int(p.exitcode or 0)


def run_site(
    site: SiteSpec, *, fake: bool = False, min_points: int = 20, in_process: bool = False
) -> dict[str, Any]:
    """Simulate, inspect and evaluate one site; returns its JSON record."""
    with tempfile.TemporaryDirectory(prefix=f"bench-{site.name}-") as tmp:
        if in_process:
            _simulate_to(site.to_dict(), tmp)
            _inspect_in(tmp, fake, min_points)
        else:
            code = _run_child(_simulate_to, site.to_dict(), tmp)
            if code != 0 or not (Path(tmp) / "simulated.json").exists():
                return {"ok": False, "error": f"simulation child exited with {code}"}
            code = _run_child(_inspect_in, tmp, fake, min_points)
            if not (Path(tmp) / "result.json").exists():
                return {"ok": False, "error": f"inspection child exited with {code} (killed?)"}
        rec: dict[str, Any] = json.loads((Path(tmp) / "result.json").read_text())
    rec["site"] = site.to_dict()
    return rec


# ---------------------------------------------------------------- pooling and targets


def _ratio(a: float, b: float) -> float | None:
    return a / b if b > 0 else None


def pool(evaluations: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Pool ``Evaluation.to_dict()`` documents: counts summed, then scores; errors weighted."""
    evs = list(evaluations)
    scores: dict[str, dict[str, Any]] = {}
    for key in SCORE_KEYS:
        c = {
            n: sum(e["scores"][key][n] for e in evs)
            for n in ("truth", "detected", "tp", "fp", "fn")
        }
        c["precision"] = _ratio(c["tp"], c["tp"] + c["fp"])
        c["recall"] = _ratio(c["tp"], c["tp"] + c["fn"])
        c["f1"] = _ratio(2 * c["tp"], 2 * c["tp"] + c["fp"] + c["fn"])
        scores[key] = c
    pairs = sum(e["role"]["pairs"] for e in evs)
    correct = sum(e["role"]["correct"] for e in evs)
    errors: dict[str, dict[str, Any]] = {}
    for e in evs:
        for key, qs in e["errors"].items():
            for q, st in qs.items():
                acc = errors.setdefault(key, {}).setdefault(
                    q, {"n": 0, "sum": 0.0, "bsum": 0.0, "max": None}
                )
                if st["n"]:
                    acc["n"] += st["n"]
                    acc["sum"] += st["n"] * st["mean"]
                    acc["bsum"] += st["n"] * st["bias"]
                    acc["max"] = st["max"] if acc["max"] is None else max(acc["max"], st["max"])
    for qs in errors.values():
        for q, acc in qs.items():
            n = acc.pop("n")
            s, b = acc.pop("sum"), acc.pop("bsum")
            qs[q] = {"n": n, "mean": _ratio(s, n), "max": acc["max"], "bias": _ratio(b, n)}
    st = {n: sum(e["stairs"][n] for e in evs) for n in ("truth", "found", "steps_exact")}
    st["steps_exact_fraction"] = _ratio(st["steps_exact"], st["found"])
    with_stairs = [e for e in evs if e["stairs"]["truth"] > 0]
    st["sites_with_stairs"] = len(with_stairs)
    st["sites_all_found"] = sum(
        1 for e in with_stairs if e["stairs"]["found"] == e["stairs"]["truth"]
    )
    return {
        "sites": len(evs),
        "scores": scores,
        "role": {"pairs": pairs, "correct": correct, "accuracy": _ratio(correct, pairs)},
        "errors": errors,
        "stairs": st,
        "unobservable": sum(len(e["observability"]["unobservable"]) for e in evs),
        "truth_components": sum(e["scores"]["tube"]["truth"] for e in evs),
    }


def _check(name: str, value: float | None, limit: float, *, at_least: bool) -> dict[str, Any]:
    met = value is not None and (value >= limit if at_least else value <= limit)
    return {"target": name, "value": value, "limit": limit, "at_least": at_least, "met": met}


def check_targets(
    pooled: Mapping[str, Mapping[str, Any]], big: Mapping[str, Any] | None
) -> list[dict[str, Any]]:
    """Every target against the pooled figures (scanners with no site are skipped)."""
    out = []
    for scanner, targets in F1_TARGETS.items():
        p = pooled.get(scanner)
        if p is None:
            continue
        for key, limit in targets.items():
            if p["scores"][key]["truth"] == 0:
                continue
            out.append(_check(f"{scanner} F1 {key}", p["scores"][key]["f1"], limit, at_least=True))
        out.append(
            _check(f"{scanner} role accuracy", p["role"]["accuracy"], ROLE_TARGET, at_least=True)
        )
        st = p["stairs"]
        if st["sites_with_stairs"]:
            frac = st["sites_all_found"] / st["sites_with_stairs"]
            out.append(_check(f"{scanner} sites with every stair found", frac, 1.0, at_least=True))
            out.append(
                _check(
                    f"{scanner} step count exact",
                    st["steps_exact_fraction"],
                    STEPS_TARGET,
                    at_least=True,
                )
            )
        if scanner == "tls":
            for (key, q), limit in TLS_ERROR_TARGETS.items():
                out.append(
                    _check(
                        f"tls mean {key} {q} error (m)",
                        p["errors"][key][q]["mean"],
                        limit,
                        at_least=False,
                    )
                )
    if big is not None and big.get("ok"):
        out.append(
            _check(
                "10M points inspect seconds", big["inspect_seconds"], BIG_SECONDS, at_least=False
            )
        )
        out.append(_check("10M points peak GB", big["peak_rss_gb"], BIG_GB, at_least=False))
    return out


# ---------------------------------------------------------------- printing


def _f(v: float | None, digits: int = 3) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def site_line(rec: Mapping[str, Any]) -> str:
    s = rec["site"]
    head = f"{s['name']:<20} {s['scanner']:<4} {s['n_bays']}x{s['n_lifts']}"
    if not rec.get("ok"):
        return f"{head}  FAILED: {rec.get('error')}"
    ev = rec["evaluation"]
    f1 = " ".join(
        f"{lab} {_f(ev['scores'][k]['f1'])}"
        for k, lab in _F1_LABEL.items()
        if ev["scores"][k]["truth"]
    )
    st = ev["stairs"]
    pos = ev["errors"]["tube"]["position"]["mean"]
    return (
        f"{head} {rec['points'] / 1e6:5.2f}M pts  {rec['inspect_seconds']:6.1f} s "
        f"{rec['peak_rss_gb']:4.1f} GB  F1 {f1}  role {_f(ev['role']['accuracy'])}  "
        f"stairs {st['found']}/{st['truth']} steps {st['steps_exact']}/{st['found']}  "
        f"axis {_f(None if pos is None else pos * 1000, 1)} mm  "
        f"unobservable {len(ev['observability']['unobservable'])}"
    )


def summary_line(
    pooled: Mapping[str, Any],
    targets: Sequence[Mapping[str, Any]],
    big: Mapping[str, Any] | None,
    n_sites: int,
) -> str:
    parts = [f"bench_inspect: {n_sites} sites"]
    for scanner, p in pooled.items():
        f1 = " ".join(
            f"{lab} {_f(p['scores'][k]['f1'])}"
            for k, lab in _F1_LABEL.items()
            if p["scores"][k]["truth"]
        )
        st = p["stairs"]
        parts.append(
            f"{scanner}: F1 {f1}, role {_f(p['role']['accuracy'])}, "
            f"stairs {st['found']}/{st['truth']}, steps exact {_f(st['steps_exact_fraction'])}"
        )
    if big is not None and big.get("ok"):
        parts.append(
            f"big {big['points'] / 1e6:.1f}M pts {big['inspect_seconds']:.1f} s "
            f"{big['peak_rss_gb']:.1f} GB"
        )
    met = sum(1 for t in targets if t["met"])
    parts.append(f"targets met {met}/{len(targets)}")
    return "; ".join(parts)


def markdown(
    pooled: Mapping[str, Any], targets: Sequence[Mapping[str, Any]], big: Mapping[str, Any] | None
) -> str:
    scanners = list(pooled)
    lines = [
        "| metric | target | " + " | ".join(scanners) + " |",
        "| --- | --- | " + " | ".join("---" for _ in scanners) + " |",
    ]
    for key, label in (("upright", "F1 uprights"), ("horizontal", "F1 horizontals (L+T+G)"),
                       ("brace", "F1 braces"), ("platform", "F1 platforms"),
                       ("toe_board", "F1 toe-boards"), ("tube", "F1 all tubes")):  # fmt: skip
        tgt = "/".join(
            f"≥ {F1_TARGETS[s][key]:.2f}" for s in scanners if key in F1_TARGETS.get(s, {})
        )
        cells = [_f(pooled[s]["scores"][key]["f1"]) for s in scanners]
        lines.append(f"| {label} | {tgt or '-'} | " + " | ".join(cells) + " |")
    lines.append(
        f"| role accuracy | ≥ {ROLE_TARGET} | "
        + " | ".join(_f(pooled[s]["role"]["accuracy"]) for s in scanners)
        + " |"
    )
    lines.append(
        "| stairs found | all | "
        + " | ".join(
            f"{pooled[s]['stairs']['found']}/{pooled[s]['stairs']['truth']}" for s in scanners
        )
        + " |"
    )
    lines.append(
        f"| step count exact | ≥ {STEPS_TARGET:.0%} | "
        + " | ".join(_f(pooled[s]["stairs"]["steps_exact_fraction"]) for s in scanners)
        + " |"
    )
    for (key, q), limit in TLS_ERROR_TARGETS.items():
        cells = [_f(_mm(pooled[s]["errors"][key][q]["mean"]), 1) for s in scanners]
        lines.append(
            f"| mean tube {q} error (mm) | ≤ {limit * 1000:.0f} (tls) | " + " | ".join(cells) + " |"
        )
    lines.append(
        "| truth components unobservable | - | "
        + " | ".join(str(pooled[s]["unobservable"]) for s in scanners)
        + " |"
    )
    if big is not None and big.get("ok"):
        lines.append("")
        lines.append(
            f"Big site ({big['points'] / 1e6:.1f}M TLS points, 6 bays x 3 lifts): inspection "
            f"{big['inspect_seconds']:.1f} s (target ≤ {BIG_SECONDS:.0f} s), peak "
            f"{big['peak_rss_gb']:.2f} GB (target ≤ {BIG_GB:.0f} GB)."
        )
    missed = [t["target"] for t in targets if not t["met"]]
    lines.append("")
    lines.append(
        f"Targets met: {len(targets) - len(missed)}/{len(targets)}"
        + (f"; missed: {', '.join(missed)}." if missed else ".")
    )
    return "\n".join(lines) + "\n"


def _mm(v: float | None) -> float | None:
    return None if v is None else v * 1000


# ---------------------------------------------------------------- main


def _header() -> str:
    """The report's opening: what it measures, the command, machine, date and commit."""
    return report_header(
        "As-built model",
        (
            "Every site of `benchmarks/sites.py` (terrestrial and SLAM scans, 2 mm and 15 mm "
            "noise, tilt, clutter, site-grid coordinates with yaw, 2-8 bays, 1-4 lifts, defects) "
            "inspected blind and scored against the truth; truth components with fewer than 20 "
            "scan points are left out. Scores are pooled per scanner."
        ),
        command=command_line("bench_inspect.py", sys.argv[1:]),
    )


def main(argv: list[str] | None = None, *, sites: Sequence[SiteSpec] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--sites", help="comma-separated site names (default: all)")
    ap.add_argument("--quick", action="store_true", help="the small sites only")
    ap.add_argument("--fake", action="store_true", help="perturbed truth instead of inspect")
    ap.add_argument("--in-process", action="store_true", help="no child processes (debugging)")
    ap.add_argument("--min-points", type=int, default=20)
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)

    chosen = list(SITES if sites is None else sites)
    if args.sites:
        names = [n.strip() for n in args.sites.split(",") if n.strip()]
        known = {s.name: s for s in chosen} | BY_NAME
        unknown = [n for n in names if n not in known]
        if unknown:
            print(
                f"bench_inspect: unknown site {unknown[0]!r}; known: {', '.join(known)}",
                file=sys.stderr,
            )
            return 2
        chosen = [known[n] for n in names]
    if args.quick:
        chosen = [s for s in chosen if s.quick]
    if not args.fake:
        try:
            resolve_inspect()
        except NoInspect as exc:
            print(f"bench_inspect: {exc}", file=sys.stderr)
            return 2

    records = []
    for site in chosen:
        rec = run_site(site, fake=args.fake, min_points=args.min_points, in_process=args.in_process)
        records.append(rec)
        print(site_line(rec), flush=True)
    ok = [r for r in records if r.get("ok")]
    pooled = {}
    for scanner in ("tls", "slam"):
        evs = [r["evaluation"] for r in ok if r["site"]["scanner"] == scanner]
        if evs:
            pooled[scanner] = pool(evs)
    big = next((r for r in records if r["site"]["big"]), None)
    targets = check_targets(pooled, big)
    failed = [r["site"]["name"] for r in records if not r.get("ok")]
    result = {
        "benchmark": "bench_inspect",
        "detector": "fake (perturbed truth)" if args.fake else "scaffscan.pipeline.inspect",
        "min_points": args.min_points,
        "pooled": pooled,
        "targets": targets,
        "failed_sites": failed,
        "sites": [
            {k: v for k, v in r.items() if k != "evaluation"} | _site_summary(r) for r in records
        ],
        "evaluations": {r["site"]["name"]: r["evaluation"] for r in ok},
        "machine": {"python": platform.python_version(), "cpus": _cpus()},
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_inspect.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "bench_inspect.md").write_text(_header() + markdown(pooled, targets, big))
    print(summary_line(pooled, targets, big, len(records)))
    if failed:
        return 1
    return 0 if all(t["met"] for t in targets) else 1


def _site_summary(rec: Mapping[str, Any]) -> dict[str, Any]:
    if not rec.get("ok"):
        return {}
    ev = rec["evaluation"]
    return {
        "f1": {k: ev["scores"][k]["f1"] for k in SCORE_KEYS},
        "role_accuracy": ev["role"]["accuracy"],
        "stairs": ev["stairs"],
        "unobservable": len(ev["observability"]["unobservable"]),
    }


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    raise SystemExit(main())
