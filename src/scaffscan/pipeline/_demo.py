"""The built-in example: simulate, scan, write, read back, inspect and score."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import Evaluation, evaluate, points_per_component
from scaffscan.io import (
    read_cloud,
    write_report,
)
from scaffscan.model import (
    InputInfo,
    Report,
)
from scaffscan.pipeline._common import Progress
from scaffscan.pipeline._inspect import inspect
from scaffscan.pipeline._simulate import simulate, write_synthetic
from scaffscan.typing import RngLike


@dataclass(frozen=True)
class DemoResult:
    """What ``scaffscan demo`` did and found."""

    cloud_path: Path
    truth_path: Path
    report_path: Path
    n_points: int
    points_per_class: dict[str, int]
    truth_counts: dict[str, int]
    n_bays: int
    n_lifts: int
    n_stair_bays: int
    round_trip_error: float
    evaluation: Evaluation
    inspect_seconds: float
    report: Report
    defects: tuple[dict[str, Any], ...] = ()
    design_path: Path | None = None


def demo(
    out_dir: str | os.PathLike[str],
    *,
    n_bays: int = 3,
    n_lifts: int = 2,
    defects: Sequence[str] = ("missing_guardrail",),
    rng: RngLike = 0,
    progress: Progress | None = None,
) -> DemoResult:
    """Simulate a site, scan it, write it, read it back, inspect it and score the inspection.

    The scan is delivered at site-grid coordinates with a random yaw, as a real one would be;
    reading it back checks that millimetres survive the trip. The inspection sees only the
    coordinates and the intensity, never the simulator's labels. ``defects`` are injected
    (default: one missing guardrail) so the safety findings have something to find, and the
    scaffold as designed (before the defects) is written as ``design.json`` and checked against
    the scan, so the design compliance has something to find too.
    """
    import time

    from scaffscan.model import SemanticClass

    gen = np.random.default_rng(rng)
    tick = progress or (lambda fraction: None)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    scan = simulate(
        n_bays=n_bays,
        n_lifts=n_lifts,
        defects=defects,
        scanner="tls",
        resolution_deg=0.12,
        yaw_deg=float(gen.uniform(0, 360)),
        offset=(835000.0, 817000.0, 35.0),
        rng=gen,
        progress=lambda f: tick(0.2 * f),
    )
    out.mkdir(parents=True, exist_ok=True)
    cloud_path, truth_path = write_synthetic(scan, out / "site.laz")
    back = read_cloud(cloud_path)
    tick(0.3)
    if len(back) != len(scan.cloud):
        raise InvalidInputError(
            f"{cloud_path}: wrote {len(scan.cloud)} points but read back {len(back)}"
        )
    err = float(np.abs(back.xyz - scan.cloud.xyz).max()) if len(back) else 0.0
    labels = back["label"]
    per_class = {c.name.lower(): int(np.count_nonzero(labels == c)) for c in SemanticClass}
    seen = points_per_component(back, scan.truth)
    blind = back.without_fields(*(k for k in ("label", "component") if k in back))
    design_path = out / "design.json"
    write_report(Report(scan.design), design_path)
    t0 = time.perf_counter()
    info = InputInfo(path=str(cloud_path), format="laz", n_points=len(back))
    report = inspect(
        blind,
        input=info,
        design=design_path,
        rng=gen,
        progress=lambda f: tick(0.3 + 0.7 * f),
    )
    seconds = time.perf_counter() - t0
    report_path = out / "report.json"
    write_report(report, report_path)
    return DemoResult(
        cloud_path=cloud_path,
        truth_path=truth_path,
        report_path=report_path,
        n_points=len(back),
        points_per_class=per_class,
        truth_counts=scan.truth.counts(),
        n_bays=n_bays,
        n_lifts=n_lifts,
        n_stair_bays=sum(1 for b in scan.truth.bays if b.stair is not None),
        round_trip_error=err,
        evaluation=evaluate(report.model, scan.truth, truth_points=seen),
        inspect_seconds=seconds,
        report=report,
        defects=tuple(scan.truth.metadata.get("defects", ())),
        design_path=design_path,
    )
