"""Benchmark: a wider sweep of degraded drawing sheets, counts and errors.

Eleven designs (:data:`CASES`: 2x1 to 5x3 bays x lifts, with and without a stair, seeds other
than bench_design's), each rendered as a scanned print would be (JPEG 70 inside the renderer,
1 px blur, a skew of +-0.5 degrees) in colour and in monochrome, written as PNG and as JPEG (a
second compression), read back with ``scaffscan.pipeline.read_design`` and scored as
``bench_design.score`` does: every count right and no redundant tube, tube length / position
errors, board errors. 44 sheets; no target of its own (bench_design holds the issue's targets):
it shows how far "degraded drawings: counts still right" carries beyond the benchmark's two.

Writes ``benchmarks/results/bench_design_sweep.json`` and ``.md`` and prints one line per sheet
and one summary line.

    python benchmarks/bench_design_sweep.py [--cases NAME,...] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, report_header
from bench_design import RESULTS, score
from scaffscan.drawing import design_origin
from scaffscan.geometry import RigidTransform
from scaffscan.synth import generate_scaffold, render_sheet, write_sheet

CASES: dict[str, tuple[int, int, bool, int, float]] = {
    "2x1s2": (2, 1, True, 2, 0.5),
    "2x2s1": (2, 2, True, 1, 0.5),
    "2x2s11": (2, 2, True, 11, -0.5),
    "3x1s2": (3, 1, False, 2, 0.5),
    "3x1s12": (3, 1, True, 12, -0.5),
    "3x2s3": (3, 2, True, 3, -0.5),
    "3x3s3": (3, 3, True, 3, 0.5),
    "3x3s13": (3, 3, True, 13, 0.5),
    "4x2s14": (4, 2, True, 14, 0.5),
    "5x3s8": (5, 3, True, 8, -0.5),
    "5x3s15": (5, 3, True, 15, 0.5),
}
"""Name -> (bays, lifts, stair, seed, skew degrees)."""


def run_case(name: str, *, colour: bool, folder: Path) -> list[dict[str, Any]]:
    """Render one case, write it as PNG and JPEG, read both back; one row per file."""
    from scaffscan.pipeline import read_design

    bays, lifts, stair, seed, skew = CASES[name]
    model = generate_scaffold(n_bays=bays, n_lifts=lifts, stair=stair, rng=seed)
    truth = model.transformed(RigidTransform(translation=-design_origin(model)))
    sheet = render_sheet(
        model, colour=colour, jpeg_quality=70, blur_px=1.0, skew_deg=skew, rng=seed
    )
    rows = []
    for ext in ("png", "jpg"):
        path = folder / f"{name}-{'colour' if colour else 'mono'}.{ext}"
        write_sheet(sheet, path)
        row: dict[str, Any] = {"case": name, "colour": colour, "file": ext}
        t0 = time.perf_counter()
        try:
            result = read_design([str(path)], recover=True)
        except Exception as exc:  # a benchmark records the failure and goes on
            row.update(ok=False, error=f"{type(exc).__name__}: {exc}",
                       traceback=traceback.format_exc(limit=4))  # fmt: skip
            rows.append(row)
            continue
        row.update(ok=True, read_seconds=round(time.perf_counter() - t0, 2),
                   problems=list(result.problems), **score(result.model, truth))  # fmt: skip
        rows.append(row)
    return rows


def _markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| case | style | file | counts right | redundant | tube length / position mm | "
        "board pos / len / width mm | read s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        style = "colour" if r["colour"] else "mono"
        if not r.get("ok"):
            lines.append(f"| {r['case']} | {style} | {r['file']} | failed: {r['error'][:60]} |"
                         " | | | |")  # fmt: skip
            continue
        lines.append(
            f"| {r['case']} | {style} | {r['file']} | {'yes' if r['counts_right'] else 'no'} | "
            f"{r['redundant']} | {r['tube_length_mm']} / {r['tube_position_mm']} | "
            f"{r['board_position_mm']} / {r['board_length_mm']} / {r['board_width_mm']} | "
            f"{r['read_seconds']} |"
        )
    return "\n".join(lines) + "\n"


def _header() -> str:
    """The report's opening: what it measures, the command, machine, date and commit."""
    return report_header(
        "Degraded drawing sheets",
        (
            "Eleven designs drawn as degraded sheets (JPEG, blur, skew), in colour and "
            "monochrome, each as PNG and as JPEG, read back and scored: counts, tube and board "
            "errors, read time."
        ),
        command=command_line("bench_design_sweep.py", sys.argv[1:]),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", help="comma-separated case names (default: all)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    names = list(CASES) if not args.cases else args.cases.split(",")
    unknown = [n for n in names if n not in CASES]
    if unknown:
        print(f"bench_design_sweep: unknown case {unknown[0]!r}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            for colour in (True, False):
                for r in run_case(name, colour=colour, folder=Path(tmp)):
                    rows.append(r)
                    style = "colour" if colour else "mono"
                    if r.get("ok"):
                        ok = "ok " if r["counts_right"] else "BAD"
                        print(f"{name:<8} {style:<6} {r['file']} counts {ok} redundant "
                              f"{r['redundant']} tube len/pos {r['tube_length_mm']}/"
                              f"{r['tube_position_mm']} mm  {r['read_seconds']} s")  # fmt: skip
                    else:
                        print(f"{name:<8} {style:<6} {r['file']} FAILED {r['error'][:90]}")
    good = [r for r in rows if r.get("ok") and r["counts_right"] and not r["redundant"]]
    by_style = {
        s: f"{sum(1 for r in good if r['colour'] == c)}/{sum(1 for r in rows if r['colour'] == c)}"
        for s, c in (("colour", True), ("mono", False))
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_design_sweep" if not args.cases else "bench_design_sweep_partial"
    doc = {
        "benchmark": "bench_design_sweep",
        "cases": CASES,
        "runs": rows,
        "counts_right": by_style,
        "read_seconds_max": max((r["read_seconds"] for r in rows if r.get("ok")), default=None),
        "wall_seconds": round(time.perf_counter() - t0, 1),
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
    }
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=str))
    (out / f"{stem}.md").write_text(_header() + _markdown(rows))
    print(f"bench_design_sweep: {len(rows)} sheets; every count right, none redundant: "
          f"colour {by_style['colour']}, mono {by_style['mono']}; "
          f"wall {doc['wall_seconds']} s")  # fmt: skip
    return 0 if len(good) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
