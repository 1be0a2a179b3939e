"""A refactoring guard: run every stage on fixed, seeded scenes and write their outputs.

A change that means to keep behaviour (a split, a rename, parameters gathered into one object)
must leave every output identical. Run it before and after and compare the two folders:

    python scripts/fingerprint.py /tmp/fp-before      # at the old commit
    python scripts/fingerprint.py /tmp/fp-after       # at the new one
    diff -r /tmp/fp-before /tmp/fp-after              # no output: behaviour kept

The scenes: a terrestrial scan with defects checked against its design (as a model, a sheet,
a monochrome degraded sheet, a 2D DXF and an IFC, with and without the stations), a SLAM scan
on another rule pack, and the designs read from each drawing. About 2 minutes on 2 cores.
``--only NAME`` runs one scene (``tls``, ``slam``, ``designs``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import scaffscan
from scaffscan import pipeline
from scaffscan.model import Report
from scaffscan.synth import render_sheet, write_design_dxf, write_design_ifc


def _clean(doc: dict[str, Any], tmp: Path) -> str:
    """The document as text, temporary paths and the version left out."""
    doc = dict(doc)
    doc.pop("generator", None)
    text = json.dumps(doc, indent=1, sort_keys=True, default=str)
    return text.replace(str(tmp), "<tmp>")


def _write(out: Path, name: str, doc: dict[str, Any], tmp: Path) -> None:
    (out / f"{name}.json").write_text(_clean(doc, tmp))
    print(f"wrote {name}", flush=True)


def _designs(scan: pipeline.SyntheticScan, tmp: Path) -> dict[str, Any]:
    import cv2

    design = scan.design
    files: dict[str, Any] = {}
    sheet = tmp / "sheet.png"
    cv2.imwrite(str(sheet), render_sheet(design).image)
    files["sheet"] = sheet
    # the sheet already passed through JPEG: written losslessly as PNG so its pixels stay
    mono = tmp / "mono.png"
    img = render_sheet(design, colour=False, jpeg_quality=70, blur_px=1.0, skew_deg=0.5)
    cv2.imwrite(str(mono), img.image)
    files["mono"] = mono
    dxf = tmp / "design.dxf"
    write_design_dxf(design, dxf)
    files["dxf"] = dxf
    ifc = tmp / "design.ifc"
    write_design_ifc(design, ifc)
    files["ifc"] = ifc
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--only", default=None)
    args = ap.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        if args.only in (None, "tls", "designs"):
            scan = pipeline.simulate(
                n_bays=3,
                n_lifts=2,
                defects=["missing_toe_board", "missing_brace"],
                scanner="tls",
                yaw_deg=23.0,
                tilt_deg=0.8,
                offset=(512300.0, 4100200.0, 35.0),
                rng=11,
            )
            files = _designs(scan, tmp)
            if args.only in (None, "designs"):
                for name, path in files.items():
                    res = pipeline.read_design(path)
                    _write(out, f"design-{name}", Report(res.model).to_dict(), tmp)
            if args.only in (None, "tls"):
                stations = scan.truth.metadata.get("stations")
                rep = pipeline.inspect(scan.cloud, design=scan.design, stations=stations)
                _write(out, "tls-model", rep.to_dict(), tmp)
                for name in ("sheet", "dxf", "ifc"):
                    rep = pipeline.inspect(scan.cloud, design=files[name], rules="osha")
                    _write(out, f"tls-{name}", rep.to_dict(), tmp)
        if args.only in (None, "slam"):
            scan = pipeline.simulate(
                n_bays=3,
                n_lifts=2,
                defects=["missing_guardrail", "tilted_platform"],
                scanner="slam",
                yaw_deg=-12.0,
                rng=5,
            )
            rep = pipeline.inspect(scan.cloud, rules="kr", design=scan.design)
            _write(out, "slam-kr", rep.to_dict(), tmp)
            sheeted = pipeline.simulate(
                n_bays=4, n_lifts=2, sheeted_bays=["B2"], scanner="tls", stair=False, rng=3
            )
            rep = pipeline.inspect(sheeted.cloud, design=sheeted.design)
            _write(out, "tls-sheeted", rep.to_dict(), tmp)
    print(f"scaffscan {scaffscan.__version__}: fingerprint in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
