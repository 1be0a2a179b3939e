"""Benchmark: read rendered designs (raster sheets, DXF, IFC) back into 3D design models.

For each design of :data:`DESIGNS` (simulated scaffolds of 1–8 bays and 1–4 lifts, with and without
a stair; one like the design-compliance study's: one working bay and a stair bay, one lift, a flight
of 7 steps), render it with ``scaffscan.synth`` as a sheet (colour or monochrome, clean or
degraded: JPEG, blur, a slight skew), as a 2D DXF and as an IFC, read each back with
``scaffscan.pipeline.read_design`` and score the design model against the truth moved into the
design frame (``scaffscan.drawing.design_origin``) with ``scaffscan.evaluate.evaluate``: per kind
counts, precision / recall / F1, redundant (extra) components, tube length, position and angle
errors, board position / length / width errors, stair step counts, and the read time per sheet.

Writes ``benchmarks/results/bench_design.json`` and ``.md`` and prints one summary line.

    python benchmarks/bench_design.py [--quick] [--designs NAME,...] [--formats sheet,dxf,ifc]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from _provenance import command_line, report_header
from scaffscan.drawing import design_origin
from scaffscan.evaluate import evaluate
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel
from scaffscan.synth import generate_scaffold

RESULTS = Path(__file__).resolve().parent / "results"


@dataclass(frozen=True, kw_only=True)
class DesignSpec:
    """One rendered design: the scaffold (``generate_scaffold`` options) and the sheet style."""

    name: str
    n_bays: int
    n_lifts: int
    stair: bool = True
    rise: float = 0.2
    seed: int = 0
    colour: bool = True
    mm_per_px: float = 4.0
    jpeg_quality: int | None = None
    blur_px: float = 0.0
    skew_deg: float = 0.0
    quick: bool = False

    @property
    def degraded(self) -> bool:
        return self.jpeg_quality is not None or self.blur_px > 0 or self.skew_deg != 0


DESIGNS: tuple[DesignSpec, ...] = (
    DesignSpec(name="study-1x1-7steps", n_bays=1, n_lifts=1, rise=0.25, seed=1, quick=True),
    DesignSpec(name="d-2x1", n_bays=2, n_lifts=1, seed=2, quick=True),
    DesignSpec(name="d-3x2", n_bays=3, n_lifts=2, seed=3),
    DesignSpec(name="d-3x2-mono", n_bays=3, n_lifts=2, seed=3, colour=False, quick=True),
    DesignSpec(name="d-4x3-nostair", n_bays=4, n_lifts=3, stair=False, seed=4),
    DesignSpec(name="d-5x2-mono", n_bays=5, n_lifts=2, seed=5, colour=False),
    DesignSpec(name="d-6x4", n_bays=6, n_lifts=4, seed=6),
    DesignSpec(name="d-8x1", n_bays=8, n_lifts=1, seed=7),
    DesignSpec(
        name="d-3x2-degraded", n_bays=3, n_lifts=2, seed=3, jpeg_quality=70, blur_px=1.0,
        skew_deg=0.5, quick=True,
    ),
    DesignSpec(
        name="d-5x3-mono-degraded", n_bays=5, n_lifts=3, seed=8, colour=False, jpeg_quality=70,
        blur_px=1.0, skew_deg=-0.5,
    ),
)  # fmt: skip
"""The suite; names are unique."""

BY_NAME = {d.name: d for d in DESIGNS}
FORMATS = ("sheet", "dxf", "ifc")


def truth_of(spec: DesignSpec) -> ScaffoldModel:
    """The scaffold of a design, in the design frame."""
    model = generate_scaffold(
        n_bays=spec.n_bays, n_lifts=spec.n_lifts, stair=spec.stair, rise=spec.rise, rng=spec.seed
    )
    return model.transformed(RigidTransform(translation=-design_origin(model)))


def _write(spec: DesignSpec, fmt: str, truth: ScaffoldModel, folder: Path) -> list[Path]:
    from scaffscan import synth

    if fmt == "sheet":
        sheet = synth.render_sheet(
            truth,
            mm_per_px=spec.mm_per_px,
            colour=spec.colour,
            jpeg_quality=spec.jpeg_quality,
            blur_px=spec.blur_px,
            skew_deg=spec.skew_deg,
            rng=spec.seed,
        )
        path = folder / f"{spec.name}.{'jpg' if spec.jpeg_quality else 'png'}"
        synth.write_sheet(sheet, path)
        return [path]
    if fmt == "dxf":
        path = folder / f"{spec.name}.dxf"
        synth.write_design_dxf(truth, path)
        return [path]
    path = folder / f"{spec.name}.ifc"
    synth.write_design_ifc(truth, path)
    return [path]


def _errors(ev: dict[str, Any], kinds: tuple[str, ...], what: str) -> float | None:
    vals = [(e[what]["mean"], e[what]["n"]) for k, e in ev["errors"].items()
            if k in kinds and what in e and e[what]["n"]]  # fmt: skip
    if not vals:
        return None
    total = sum(n for _, n in vals)
    return float(sum(m * n for m, n in vals) / total)


TUBES = ("upright", "ledger", "transom", "guardrail", "brace", "raker")
BOARDS = ("platform", "toe_board")


def score(design: ScaffoldModel, truth: ScaffoldModel) -> dict[str, Any]:
    """Counts per kind, redundant components, errors (mm and degrees) of a design vs the truth."""
    ev = evaluate(design, truth).to_dict()
    counts = {k: {"truth": v["truth"], "design": v["detected"], "matched": v["tp"]}
              for k, v in ev["scores"].items() if v["truth"] or v["detected"]}  # fmt: skip
    right = all(v["truth"] == v["design"] == v["matched"] for v in counts.values())
    redundant = sum(v["design"] - v["matched"] for v in counts.values())
    steps = [(s.shape.n_steps) for s in truth.of_kind("stair")]  # type: ignore[union-attr]
    got = [(s.shape.n_steps) for s in design.of_kind("stair")]  # type: ignore[union-attr]

    def mm(v: float | None) -> float | None:
        return None if v is None else round(1000 * v, 2)

    return {
        "counts": counts,
        "counts_right": right,
        "redundant": int(redundant),
        "steps_truth": sorted(steps),
        "steps_design": sorted(got),
        "tube_length_mm": mm(_errors(ev, TUBES, "length")),
        "tube_position_mm": mm(_errors(ev, TUBES, "position")),
        "tube_angle_deg": _errors(ev, TUBES, "angle_deg"),
        "board_position_mm": mm(_errors(ev, BOARDS, "centre")),
        "board_length_mm": mm(_errors(ev, BOARDS, "length")),
        "board_width_mm": mm(_errors(ev, BOARDS, "width")),
    }


def run_one(spec: DesignSpec, fmt: str) -> dict[str, Any]:
    from scaffscan.pipeline import read_design

    truth = truth_of(spec)
    with tempfile.TemporaryDirectory() as tmp:
        paths = _write(spec, fmt, truth, Path(tmp))
        t0 = time.perf_counter()
        try:
            result = read_design([str(p) for p in paths], recover=True)
        except Exception as exc:  # a benchmark records the failure and goes on
            return {"design": spec.name, "format": fmt, "ok": False,
                    "error": f"{type(exc).__name__}: {exc}",
                    "traceback": traceback.format_exc(limit=4)}  # fmt: skip
        seconds = time.perf_counter() - t0
    out = {"design": spec.name, "format": fmt, "ok": True, "read_seconds": round(seconds, 2),
           "problems": list(result.problems), **score(result.model, truth)}  # fmt: skip
    return out


def _targets(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    def pick(fmt: str, clean: bool | None = None) -> list[dict[str, Any]]:
        return [r for r in rows if r["format"] == fmt and r.get("ok")
                and (clean is None or (not BY_NAME[r["design"]].degraded) == clean)]  # fmt: skip

    def mean(rs: list[dict[str, Any]], key: str) -> float | None:
        vals = [r[key] for r in rs if r.get(key) is not None]
        return None if not vals else float(np.mean(vals))

    clean = [r for r in pick("sheet", clean=True) if BY_NAME[r["design"]].colour]
    mono = [r for r in pick("sheet", clean=True) if not BY_NAME[r["design"]].colour]
    degraded = pick("sheet", clean=False)
    whole = sum(r["counts_right"] and r["redundant"] == 0 for r in clean)
    failed = [r for r in rows if not r.get("ok")]
    t: dict[str, dict[str, Any]] = {
        "clean colour sheets: every count right, no redundant tube": {
            "value": f"{whole}/{len(clean)}",
            "met": bool(clean) and all(r["counts_right"] and r["redundant"] == 0 for r in clean),
        },
        "clean colour sheets: tube length error (mm, mean)": {
            "value": mean(clean, "tube_length_mm"), "target": 2.0},
        "clean colour sheets: tube position error (mm, mean)": {
            "value": mean(clean, "tube_position_mm"), "target": 5.0},
        "clean colour sheets: tube angle error (deg, mean)": {
            "value": mean(clean, "tube_angle_deg"), "target": 0.1},
        "clean colour sheets: board centre / length / width (mm, mean)": {
            "value": max((v for v in (mean(clean, "board_position_mm"),
                                       mean(clean, "board_length_mm"),
                                       mean(clean, "board_width_mm")) if v is not None),
                         default=None), "target": 10.0},
        "clean monochrome sheets: every count right, no redundant tube": {
            "value": f"{sum(r['counts_right'] and r['redundant'] == 0 for r in mono)}/{len(mono)}",
            "met": bool(mono) and all(r["counts_right"] and r["redundant"] == 0 for r in mono),
        },
        "degraded sheets: every count right": {
            "value": f"{sum(r['counts_right'] for r in degraded)}/{len(degraded)}",
            "met": bool(degraded) and all(r["counts_right"] for r in degraded),
        },
        "sheet read time (s, max)": {
            "value": max((r["read_seconds"] for r in pick("sheet")), default=None),
            "target": 10.0},
        "dxf: every count right": {
            "value": f"{sum(r['counts_right'] for r in pick('dxf'))}/{len(pick('dxf'))}",
            "met": bool(pick("dxf")) and all(r["counts_right"] for r in pick("dxf"))},
        "ifc: every count right": {
            "value": f"{sum(r['counts_right'] for r in pick('ifc'))}/{len(pick('ifc'))}",
            "met": bool(pick("ifc")) and all(r["counts_right"] for r in pick("ifc"))},
        "no run failed": {"value": len(failed), "met": not failed},
    }  # fmt: skip
    for v in t.values():
        if "met" not in v:
            v["met"] = v["value"] is not None and v["value"] <= v["target"]
    return t


def _markdown(rows: list[dict[str, Any]], targets: dict[str, dict[str, Any]]) -> str:
    def f(v: Any) -> str:
        return "-" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))

    lines = ["| figure | target | measured | met |", "| --- | --- | --- | --- |"]
    for name, t in targets.items():
        lines.append(f"| {name} | {f(t.get('target', 'all'))} | {f(t['value'])} | "
                     f"{'yes' if t['met'] else 'no'} |")  # fmt: skip
    lines += ["", "| design | format | counts right | redundant | steps (truth / read) | tube "
              "length / position mm, angle deg | board pos / len / width mm | read s |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for r in rows:
        if not r.get("ok"):
            lines.append(f"| {r['design']} | {r['format']} | FAILED: {r['error'][:80]} |||||||")
            continue
        lines.append(
            f"| {r['design']} | {r['format']} | {'yes' if r['counts_right'] else 'no'} | "
            f"{r['redundant']} | {r['steps_truth']} / {r['steps_design']} | "
            f"{f(r['tube_length_mm'])} / {f(r['tube_position_mm'])}, {f(r['tube_angle_deg'])} | "
            f"{f(r['board_position_mm'])} / {f(r['board_length_mm'])} / "
            f"{f(r['board_width_mm'])} | {r['read_seconds']} |"
        )
    return "\n".join(lines) + "\n"


def _header() -> str:
    """The report's opening: what it measures, the command, machine, date and commit."""
    return report_header(
        "Design drawings",
        (
            "Rendered designs (1-8 bays, 1-4 lifts, with and without a stair, colour and "
            "monochrome, clean and degraded) read back from a sheet, a 2D DXF and an IFC, and "
            "scored against the truth in the design frame."
        ),
        command=command_line("bench_design.py", sys.argv[1:]),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick designs only")
    ap.add_argument("--designs", help="comma-separated design names (default: all)")
    ap.add_argument("--formats", default=",".join(FORMATS), help="sheet,dxf,ifc")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    specs = [d for d in DESIGNS if not args.quick or d.quick]
    if args.designs:
        names = args.designs.split(",")
        unknown = [n for n in names if n not in BY_NAME]
        if unknown:
            print(f"bench_design: unknown design {unknown[0]!r}", file=sys.stderr)
            return 2
        specs = [BY_NAME[n] for n in names]
    formats = [f for f in args.formats.split(",") if f]
    t0 = time.perf_counter()
    rows = []
    for spec in specs:
        for fmt in formats:
            row = run_one(spec, fmt)
            rows.append(row)
            if row["ok"]:
                print(f"{spec.name:<22} {fmt:<5} counts {'ok ' if row['counts_right'] else 'BAD'}"
                      f" redundant {row['redundant']} tube len/pos {row['tube_length_mm']}/"
                      f"{row['tube_position_mm']} mm  {row['read_seconds']} s")  # fmt: skip
            else:
                print(f"{spec.name:<22} {fmt:<5} FAILED {row['error'][:100]}")
    targets = _targets(rows)
    met = sum(t["met"] for t in targets.values())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_design_quick" if (args.quick or args.designs) else "bench_design"
    doc = {
        "benchmark": "bench_design",
        "designs": [asdict(s) for s in specs],
        "formats": formats,
        "runs": rows,
        "targets": targets,
        "wall_seconds": round(time.perf_counter() - t0, 1),
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
    }
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=str))
    (out / f"{stem}.md").write_text(_header() + _markdown(rows, targets))
    print(f"bench_design: {len(specs)} designs x {len(formats)} formats; targets met "
          f"{met}/{len(targets)}; wall {doc['wall_seconds']} s")  # fmt: skip
    return 0 if met == len(targets) else 1


if __name__ == "__main__":
    sys.exit(main())
