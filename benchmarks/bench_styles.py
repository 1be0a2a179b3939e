"""Benchmark: design drawings in many offices' styles (issue 17), raster and PDF.

Three parts:

1. **single choices**: one design drawn with each style choice of ``scaffscan.synth.Style``
   alone changed from the project's own style (captions above / beside / absent, first angle,
   one view per image, an office title block, a border, grid bubbles, notes, a north arrow,
   tubes filled or as centre lines, boards hatched or outlined, dimension ticks and dots,
   numbers under or inside their line, vertical text downwards, another font, monochrome,
   2 and 10 mm/px): which choices the reader reads.
2. **random styles x designs**: ``Style.random(seed)`` (every choice drawn at once) with a
   design drawn from the same seed (1-5 bays, 1-3 lifts, a stair or none); the seeds of the
   TUNED set (0, 1, 2, ...) were looked at while the reader was changed, the HELD-OUT seeds
   (100 000 and up) never were: both reported apart.
3. **PDF**: vector PDFs (``write_design_pdf``, 1:50 and 1:100) of the designs, and scanned
   PDFs (``write_scanned_pdf`` of a sheet, JPEG 90 at 200 dpi).

Per sheet: counts exact (every kind), every view identified, tube length and position errors
(mean, mm; also scaled to 4 mm/px: times 4 / mm_per_px), board errors, read time.

Writes ``benchmarks/results/bench_styles[_quick].json`` and ``.md`` and prints one summary line.

    python benchmarks/bench_styles.py [--quick] [--n N]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from _provenance import command_line, json_default, report_header
from bench_design import score
from scaffscan.drawing import design_origin
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel
from scaffscan.synth import (
    FONTS,
    Style,
    generate_scaffold,
    render_sheet,
    write_design_pdf,
    write_scanned_pdf,
    write_sheet,
)

RESULTS = Path(__file__).resolve().parent / "results"
TUNED_SEEDS = range(0, 1000)
"""Style seeds looked at while the reader was tuned."""
HELD_OUT_SEEDS = range(100_000, 101_000)
"""Style seeds never looked at while tuning: the held-out styles."""
SINGLE_CHOICES: dict[str, dict[str, Any]] = {
    "default": {},
    "caption above": {"caption": "above"},
    "caption beside": {"caption": "beside"},
    "caption absent": {"caption": "absent"},
    "first angle": {"projection": "first"},
    "one view per image": {"separate": True},
    "one view per image, captions above": {"separate": True, "caption": "above"},
    "one view per image, no captions": {"separate": True, "caption": "absent"},
    "office title block": {"title": "office"},
    "border": {"border": True},
    "grid bubbles": {"grid": True},
    "notes": {"notes": True},
    "north arrow": {"north_arrow": True},
    "tubes filled": {"tube": "filled"},
    "tubes centre lines": {"tube": "centre"},
    "boards hatched": {"board": "hatch"},
    "boards outlined": {"board": "outline"},
    "dimension ticks": {"dim_end": "tick"},
    "dimension dots": {"dim_end": "dot"},
    "numbers under the line": {"dim_text": "below"},
    "numbers inside the line": {"dim_text": "inside"},
    "vertical text downwards": {"vertical_text": "down"},
    "font triplex": {"font": FONTS[3]},
    "font italic": {"font": FONTS[5]},
    "monochrome": {"colour": False},
    "monochrome, border and title": {"colour": False, "border": True, "title": "office"},
    "2 mm/px": {"mm_per_px": 2.0},
    "10 mm/px": {"mm_per_px": 10.0},
    "scanned (skew, blur, JPEG, speckle)": {
        "skew_deg": 0.5, "blur_px": 0.7, "jpeg_quality": 80, "noise": 0.0005,
    },
}  # fmt: skip
"""Each style choice alone (the rest the project's own style)."""
QUICK_SINGLE = (
    "default",
    "caption above",
    "one view per image, no captions",
    "first angle",
    "numbers inside the line",
    "tubes filled",
    "boards outlined",
    "monochrome",
)
SINGLE_DESIGN = {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 5}


def design_for(seed: int) -> dict[str, Any]:
    """The design drawn with style ``seed``: 1-5 bays, 1-3 lifts, a stair (where two bays or
    more) in two thirds of them."""
    g = np.random.default_rng(seed + 7)
    n_bays = int(g.integers(1, 6))
    return {"n_bays": n_bays, "n_lifts": int(g.integers(1, 4)),
            "stair": bool(n_bays >= 2 and g.random() < 2 / 3), "rng": seed}  # fmt: skip


def _truth(spec: dict[str, Any]) -> ScaffoldModel:
    model = generate_scaffold(**spec)
    return model.transformed(RigidTransform(translation=-design_origin(model)))


def _read(paths: list[Path]) -> tuple[Any, float, float]:
    """The design read (recover) from the files; its wall and CPU seconds (the CPU time is
    the figure to trust on a shared, loaded machine)."""
    from scaffscan.pipeline import read_design

    t0, c0 = time.perf_counter(), time.process_time()
    res = read_design([str(p) for p in paths], recover=True)
    return res, time.perf_counter() - t0, time.process_time() - c0


def _row(kind: str, name: str, spec: dict[str, Any], style: Style | None,
         write: Any) -> dict[str, Any]:  # fmt: skip
    truth = _truth(spec)
    row: dict[str, Any] = {"part": kind, "name": name, "design": spec,
                           "style": None if style is None else style.changed()}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        try:
            paths = write(truth, Path(tmp))
            res, seconds, cpu = _read(paths)
        except Exception as exc:  # a benchmark records the failure and goes on
            row.update(ok=False, counts_right=False, views_identified=False,
                       error=f"{type(exc).__name__}: {exc}"[:300],
                       traceback=traceback.format_exc(limit=3))  # fmt: skip
            return row
    views = res.model.metadata.get("views", ["front", "plan", "side"])
    mm_px = 4.0 if style is None else float(style.mm_per_px)
    sc = score(res.model, truth)
    row.update(ok=True, read_seconds=round(seconds, 2), read_cpu_seconds=round(cpu, 2),
               problems=list(res.problems)[:5],
               warnings=list(res.warnings)[:5], mm_per_px=mm_px,
               views_identified=sorted(views) == ["front", "plan", "side"],
               told_by=res.model.metadata.get("views_told_by"), **sc)  # fmt: skip
    for key in ("tube_length_mm", "tube_position_mm"):
        v = row.get(key)
        row[f"{key}_at_4"] = None if v is None else round(v * 4.0 / mm_px, 2)
    return row


def _sheet_writer(style: Style, seed: int) -> Any:
    def write(truth: ScaffoldModel, folder: Path) -> list[Path]:
        suffix = ".jpg" if style.jpeg_quality else ".png"
        return list(write_sheet(render_sheet(truth, style=style, rng=seed),
                                folder / f"sheet{suffix}"))  # fmt: skip

    return write


def _vector_writer(scale: int) -> Any:
    def write(truth: ScaffoldModel, folder: Path) -> list[Path]:
        return [write_design_pdf(truth, folder / "drawing.pdf", scale=scale)]

    return write


def _scanned_writer(truth: ScaffoldModel, folder: Path) -> list[Path]:
    sheet = render_sheet(truth)
    return [write_scanned_pdf(sheet.image, folder / "scan.pdf", dpi=200, jpeg_quality=90)]


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    def mean(rs: list[dict[str, Any]], key: str) -> float | None:
        vals = [r[key] for r in rs if r.get(key) is not None]
        return None if not vals else round(float(np.mean(vals)), 2)

    def part(rs: list[dict[str, Any]]) -> dict[str, Any]:
        ok = [r for r in rs if r.get("ok")]
        return {
            "sheets": len(rs),
            "counts_exact": sum(bool(r.get("counts_right")) for r in rs),
            "counts_exact_fraction": round(
                sum(bool(r.get("counts_right")) for r in rs) / max(len(rs), 1), 3
            ),
            "views_identified": sum(bool(r.get("views_identified")) for r in rs),
            "failed": sum(not r.get("ok") for r in rs),
            "tube_length_mm": mean(ok, "tube_length_mm"),
            "tube_position_mm": mean(ok, "tube_position_mm"),
            "tube_length_mm_at_4": mean(ok, "tube_length_mm_at_4"),
            "tube_position_mm_at_4": mean(ok, "tube_position_mm_at_4"),
            "board_position_mm": mean(ok, "board_position_mm"),
            "board_length_mm": mean(ok, "board_length_mm"),
            "read_seconds_max": max((r["read_seconds"] for r in ok), default=None),
            "read_seconds_mean": mean(ok, "read_seconds"),
            "read_cpu_seconds_max": max((r["read_cpu_seconds"] for r in ok), default=None),
            "read_cpu_seconds_mean": mean(ok, "read_cpu_seconds"),
        }

    return {
        name: part([r for r in rows if r["part"] == name])
        for name in ("single", "tuned", "held-out", "pdf-vector", "pdf-scanned")
        if any(r["part"] == name for r in rows)
    }


def _markdown(rows: list[dict[str, Any]], summary: dict[str, Any]) -> str:
    def f(v: Any) -> str:
        return "-" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))

    keys = (
        "sheets", "counts_exact", "counts_exact_fraction", "views_identified", "failed",
        "tube_length_mm", "tube_position_mm", "tube_length_mm_at_4", "tube_position_mm_at_4",
        "board_position_mm", "board_length_mm", "read_seconds_mean", "read_seconds_max",
        "read_cpu_seconds_mean", "read_cpu_seconds_max",
    )  # fmt: skip
    lines = ["| set | " + " | ".join(keys) + " |", "|" + " --- |" * (len(keys) + 1)]
    for name, s in summary.items():
        lines.append(f"| {name} | " + " | ".join(f(s[k]) for k in keys) + " |")
    lines += ["", "| set | sheet | style | design | counts | views | tube len / pos mm | "
              "board mm | read s | what went wrong |", "|" + " --- |" * 10]  # fmt: skip
    for r in rows:
        d = r["design"]
        design = f"{d['n_bays']}x{d['n_lifts']}{'+stair' if d.get('stair', True) else ''}"
        style = ", ".join(f"{k}={v}" for k, v in (r.get("style") or {}).items()
                          if k != "drawing_number")  # fmt: skip
        if not r.get("ok"):
            lines.append(f"| {r['part']} | {r['name']} | {style} | {design} | FAILED | | | | | "
                         f"{r['error'][:120]} |")  # fmt: skip
            continue
        wrong = "" if r["counts_right"] else ", ".join(
            f"{k} {v['design']}/{v['truth']}" for k, v in r["counts"].items()
            if v["design"] != v["truth"] or v["matched"] != v["truth"])  # fmt: skip
        lines.append(
            f"| {r['part']} | {r['name']} | {style} | {design} | "
            f"{'exact' if r['counts_right'] else 'no'} | "
            f"{'yes' if r['views_identified'] else 'no'} | {f(r['tube_length_mm'])} / "
            f"{f(r['tube_position_mm'])} | {f(r['board_position_mm'])} | {r['read_seconds']} | "
            f"{wrong[:120]} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="a few single choices, 4 tuned and 4 held-out styles, 2 PDFs each",
    )
    ap.add_argument("--n", type=int, default=None,
                    help="random styles per set (default 30, quick 4)")  # fmt: skip
    ap.add_argument("--parts", default="single,tuned,held-out,pdf",
                    help="comma-separated parts to run")  # fmt: skip
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    args = ap.parse_args(argv)
    n = args.n if args.n is not None else (4 if args.quick else 30)
    parts = set(args.parts.split(","))
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []

    def record(row: dict[str, Any]) -> None:
        rows.append(row)
        state = ("ok   " if row.get("counts_right") else "WRONG") if row.get("ok") else "FAIL "
        print(f"{row['part']:<11} {row['name'][:38]:<38} {state} "
              f"{row.get('read_seconds', '-')} s (cpu {row.get('read_cpu_seconds', '-')} s)",
              flush=True)  # fmt: skip

    if "single" in parts:
        names = QUICK_SINGLE if args.quick else tuple(SINGLE_CHOICES)
        for name in names:
            style = Style(**SINGLE_CHOICES[name])
            record(_row("single", name, SINGLE_DESIGN, style, _sheet_writer(style, 1)))
    for part, seeds in (("tuned", TUNED_SEEDS), ("held-out", HELD_OUT_SEEDS)):
        if part not in parts:
            continue
        for seed in seeds[:n]:
            style = Style.random(seed)
            record(_row(part, f"style {seed}", design_for(seed), style,
                        _sheet_writer(style, seed)))  # fmt: skip
    if "pdf" in parts:
        n_pdf = 2 if args.quick else 8
        for k in range(n_pdf):
            spec = design_for(200_000 + k)
            for scale in (50, 100):
                record(_row("pdf-vector", f"design {k} at 1:{scale}", spec, None,
                            _vector_writer(scale)))  # fmt: skip
        for k in range(1 if args.quick else 3):
            record(_row("pdf-scanned", f"design {k}", design_for(200_000 + k), None,
                        _scanned_writer))  # fmt: skip
    summary = _summary(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_styles_quick" if args.quick else "bench_styles"
    doc = {"benchmark": "bench_styles", "quick": args.quick, "n": n, "summary": summary,
           "runs": rows, "wall_seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=json_default))
    header = report_header(
        "Design drawings in many styles",
        "Sheets drawn with each style choice alone, random styles (tuned and held-out seeds) "
        "over random designs, vector and scanned PDFs; read back and scored against the truth.",
        command=command_line("bench_styles.py", sys.argv[1:] if argv is None else argv),
    )
    (out / f"{stem}.md").write_text(header + _markdown(rows, summary))
    line = "; ".join(
        f"{k} {s['counts_exact']}/{s['sheets']} exact, {s['views_identified']} views"
        for k, s in summary.items()
    )
    print(f"bench_styles: {line}; wall {doc['wall_seconds']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
