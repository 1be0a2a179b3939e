"""The design-compliance benchmark suite (``bench_compliance.py``): designs, changes, scans.

Each :class:`ComplianceSite` is one design (the *clean* model from ``generate_scaffold``) and the
scaffold as erected: the clean model with a list of :class:`Change` injected by
``scaffscan.synth.inject_defect`` with explicit places and sizes (removed tubes, a removed
platform and toe-board, an extra and a missing stair step, a moved upright, a longer bay). The
erected scaffold is built into a site, scanned (TLS or SLAM) and placed (a yaw, site-grid
coordinates, a small tilt), and the scan is inspected against the design written in each of the
site's ``formats``:

- ``json``: the clean model as a design.json (report schema, source ``design``), in the
  scaffold's own local frame (ground z = 0);
- ``dxf``: ``scaffscan.synth.write_design_dxf`` (2D views, millimetres, origin at the minimum
  corner, see ``scaffscan.drawing.design_origin``);
- ``sheet``: ``scaffscan.synth.render_sheet`` + ``write_sheet`` (a PNG of the three views).

and against the bad designs in ``bad`` (each must be refused or flagged, never forced):

- ``other``: the design.json of a different scaffold (other bay sizes; no transform lands
  enough uprights): ``DesignMismatchError``;
- ``mm``: the clean design.json written in millimetres: ``DesignMismatchError`` naming the
  units;
- ``mirrored``: the clean model mirrored (x -> -x) as a design.json: aligned with
  ``mirrored`` set.

The suite: 10 designs (1 to 8 bays, 1 to 4 lifts, with and without a stair; ``study-1x1-7to8``
is the study's: one working bay and a stair bay, one lift, a flight designed with 7 steps and
built with 8), TLS at 0.12 to 0.16 degrees and SLAM at 0.3, one site with a bay wrapped in
sheeting (``sheeted_bays``), and the ``big`` site: about 10M TLS points against a 354-component
design, the speed case (skipped by ``--quick``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

__all__ = [
    "BAD_DESIGNS",
    "BY_NAME",
    "FORMATS",
    "GRID",
    "SITES",
    "Change",
    "ComplianceSite",
]

GRID = (835000.0, 817000.0, 35.0)
"""Site-grid coordinates (easting, northing, height), metres."""
FORMATS = ("json", "dxf", "sheet")
BAD_DESIGNS = ("other", "mm", "mirrored")


@dataclass(frozen=True)
class Change:
    """One injected difference: ``inject_defect(model, defect, **options)``."""

    defect: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"defect": self.defect, "options": dict(self.options)}


def _c(defect: str, **options: Any) -> Change:
    return Change(defect, options)


@dataclass(frozen=True, kw_only=True)
class ComplianceSite:
    """One design, the changes made when it was erected, the scan and the design formats."""

    name: str
    n_bays: int
    n_lifts: int
    stair: bool = True
    rise: float = 0.2
    bay_length: float | tuple[float, ...] = 2.07
    changes: tuple[Change, ...] = ()
    scanner: Literal["tls", "slam"] = "tls"
    resolution_deg: float = 0.14
    yaw_deg: float = 0.0
    tilt_deg: float = 0.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sheeted_bays: tuple[str, ...] = ()
    formats: tuple[str, ...] = ("json",)
    bad: tuple[str, ...] = ()
    seed: int = 0
    quick: bool = False
    big: bool = False

    # ---------------------------------------------------------------- models

    def clean(self) -> Any:
        """The design: the scaffold as drawn, local frame (façade +x, wall y = 0, ground z = 0)."""
        from scaffscan.synth import generate_scaffold

        length: Any = (
            list(self.bay_length) if isinstance(self.bay_length, tuple) else self.bay_length
        )
        return generate_scaffold(
            n_bays=self.n_bays, n_lifts=self.n_lifts, stair=self.stair, rise=self.rise,
            bay_length=length, rng=self.seed,
        )  # fmt: skip

    def erected(self, clean: Any | None = None) -> Any:
        """The clean model with every change injected, in order (``metadata["defects"]``)."""
        from scaffscan.synth import inject_defect

        model = self.clean() if clean is None else clean
        gen = np.random.default_rng(self.seed)
        for ch in self.changes:
            model = inject_defect(model, ch.defect, rng=gen, **dict(ch.options))
        return model

    def placement(self) -> Any:
        """Local frame -> the frame the scan is delivered in."""
        from scaffscan.synth import placement

        return placement(yaw_deg=self.yaw_deg, tilt_deg=self.tilt_deg, offset=self.offset)

    def scan(self, erected: Any) -> Any:
        """The placed scan of the erected scaffold, simulator truth fields removed."""
        return self.scan_and_counts(erected)[0]

    def scan_and_counts(self, erected: Any) -> tuple[Any, dict[str, int]]:
        """The placed scan (truth fields removed) and the number of its points on each
        component of the erected scaffold (by id)."""
        from scaffscan.synth import build_site, scan_slam, scan_tls

        site = build_site(erected, rng=self.seed, sheeted_bays=self.sheeted_bays)
        if self.scanner == "tls":
            cloud = scan_tls(site, angular_resolution_deg=self.resolution_deg, rng=self.seed)
        else:
            cloud = scan_slam(site, horizontal_resolution_deg=self.resolution_deg, rng=self.seed)
        comp = np.asarray(cloud["component"])
        hits = np.bincount(comp[comp >= 0], minlength=len(site.model.components))
        counts = {c.id: int(hits[k]) for k, c in enumerate(site.model.components)}
        cloud = cloud.without_fields(*(f for f in ("label", "component") if f in cloud))
        return cloud.transformed(self.placement()), counts

    def stations(self, erected: Any) -> Any:
        """Where the terrestrial scanner of :meth:`scan` stood (k, 3), placed as the scan is;
        ``None`` for a SLAM scan (its path is not given to the check)."""
        from scaffscan.synth import build_site, default_stations

        if self.scanner != "tls":
            return None
        site = build_site(erected, rng=self.seed, sheeted_bays=self.sheeted_bays)
        return self.placement().apply(default_stations(site))

    # ---------------------------------------------------------------- design files

    def write_design(self, fmt: str, clean: Any, folder: Path) -> Path:
        """Write the design (``fmt`` in FORMATS or BAD_DESIGNS) under ``folder``; its path."""
        from scaffscan import synth

        folder.mkdir(parents=True, exist_ok=True)
        if fmt == "json":
            return _write_json(clean, folder / f"{self.name}.design.json")
        if fmt == "dxf":
            path = folder / f"{self.name}.dxf"
            synth.write_design_dxf(clean, path)
            return path
        if fmt == "sheet":
            path = folder / f"{self.name}.png"
            synth.write_sheet(synth.render_sheet(clean, rng=self.seed), path)
            return path
        if fmt == "mm":
            return _write_json(clean.scaled(1000.0), folder / f"{self.name}.mm.design.json")
        if fmt == "mirrored":
            from scaffscan.register import mirror_model

            return _write_json(mirror_model(clean), folder / f"{self.name}.mirrored.design.json")
        if fmt == "other":
            return _write_json(other_scaffold(self), folder / f"{self.name}.other.design.json")
        raise ValueError(f"unknown design format {fmt!r}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["changes"] = [c.to_dict() for c in self.changes]
        for k in ("offset", "sheeted_bays", "formats", "bad"):
            d[k] = list(d[k])
        if isinstance(self.bay_length, tuple):
            d["bay_length"] = list(self.bay_length)
        return d


def _write_json(model: Any, path: Path) -> Path:
    from scaffscan.io import write_report
    from scaffscan.model import InputInfo, ModelSource, Report

    design = replace(model, source=ModelSource.DESIGN)
    info = InputInfo(path=str(path), format="json", n_points=0)
    write_report(Report(design, input=info, extra={"notes": []}), path)
    return path


def other_scaffold(site: ComplianceSite) -> Any:
    """A different scaffold for ``site`` (bays 1.57 x 1.09, uprights on another grid)."""
    from scaffscan.synth import generate_scaffold

    return generate_scaffold(
        n_bays=max(2, site.n_bays), n_lifts=site.n_lifts, bay_length=1.57, bay_width=1.09,
        stair=False, rng=site.seed,
    )  # fmt: skip


# ---------------------------------------------------------------- the suite

_T, _S = 0.14, 0.3

SITES: tuple[ComplianceSite, ...] = (
    ComplianceSite(
        name="study-1x1-7to8", n_bays=1, n_lifts=1, rise=0.25,
        changes=(_c("extra_stair_step", lift=1),),
        resolution_deg=0.12, yaw_deg=37.0, offset=GRID, tilt_deg=0.5,
        formats=("json", "sheet"), seed=11, quick=True,
    ),
    ComplianceSite(
        name="c-3x2-tls", n_bays=3, n_lifts=2,
        changes=(
            _c("missing_member", kind="ledger", bay="B1", lift=2),
            _c("missing_member", kind="transom", bay="B3", lift=1),
            _c("missing_guardrail", bay="B2", lift=2, rail="top", side="outer"),
            _c("missing_platform", bay="B2", lift=1),
            _c("moved_upright", upright="U5", offset=0.3),
        ),
        resolution_deg=_T, yaw_deg=152.0, offset=GRID, tilt_deg=1.0,
        formats=("json", "dxf"), bad=("other", "mm", "mirrored"), seed=21, quick=True,
    ),
    ComplianceSite(
        name="c-2x1-nostair", n_bays=2, n_lifts=1, stair=False,
        changes=(
            _c("missing_toe_board", bay="B1", lift=1, side="outer"),
            _c("missing_member", kind="brace", bay="B1", lift=1),
        ),
        resolution_deg=_T, yaw_deg=-63.0, formats=("json", "dxf", "sheet"), seed=31,
    ),
    ComplianceSite(
        name="c-4x2-long", n_bays=4, n_lifts=2,
        changes=(
            _c("oversized_bay", bay="B4", length=3.6),
            _c("missing_stair_step", lift=2),
            _c("missing_brace", bay="B1", lift=2),
        ),
        resolution_deg=_T, yaw_deg=288.0, offset=GRID, tilt_deg=1.5,
        formats=("json", "sheet"), seed=41,
    ),
    ComplianceSite(
        name="c-5x3-tls", n_bays=5, n_lifts=3,
        changes=(
            _c("missing_member", kind="guardrail", bay="B3", lift=3),
            _c("missing_member", kind="upright", bay="B2"),
            _c("missing_toe_board", bay="B1", lift=2, side="end"),
            _c("moved_upright", upright="U8", offset=-0.25),
            _c("extra_stair_step", lift=2),
        ),
        resolution_deg=_T, yaw_deg=211.0, offset=GRID, formats=("json", "dxf"), seed=51,
    ),
    ComplianceSite(
        name="c-3x3-sheeted", n_bays=3, n_lifts=3, sheeted_bays=("B2",),
        changes=(
            _c("missing_platform", bay="B1", lift=2),
            _c("missing_member", kind="ledger", bay="B3", lift=1),
        ),
        resolution_deg=_T, yaw_deg=95.0, offset=GRID, formats=("json",), seed=61, quick=True,
    ),
    ComplianceSite(
        name="c-8x1-mixed", n_bays=8, n_lifts=1,
        bay_length=(2.07, 2.07, 2.57, 2.07, 2.07, 1.57, 2.07, 2.07),
        changes=(
            _c("missing_member", kind="transom", bay="B6", lift=1),
            _c("missing_platform", bay="B3", lift=1),
            _c("moved_upright", upright="U11", offset=0.35),
        ),
        resolution_deg=0.16, yaw_deg=12.0, formats=("json", "dxf"), seed=71,
    ),
    ComplianceSite(
        name="c-2x4-tall", n_bays=2, n_lifts=4,
        changes=(
            _c("missing_guardrail", bay="B1", lift=3, rail="mid", side="outer"),
            _c("missing_member", kind="ledger", bay="B2", lift=4),
            _c("missing_stair_step", lift=3),
        ),
        resolution_deg=_T, yaw_deg=330.0, offset=GRID, tilt_deg=1.0, formats=("json", "dxf"),
        seed=81,
    ),
    ComplianceSite(
        name="c-slam-4x2", n_bays=4, n_lifts=2, scanner="slam", resolution_deg=_S,
        changes=(
            _c("missing_platform", bay="B3", lift=2),
            _c("missing_member", kind="ledger", bay="B1", lift=1),
            _c("moved_upright", upright="U5", offset=-0.3),
            _c("extra_stair_step", lift=1),
        ),
        yaw_deg=47.0, offset=GRID, tilt_deg=1.0, formats=("json", "dxf"), seed=91, quick=True,
    ),
    ComplianceSite(
        name="c-slam-3x2-long", n_bays=3, n_lifts=2, scanner="slam", resolution_deg=_S,
        changes=(
            _c("oversized_bay", bay="B3", length=3.8),
            _c("missing_toe_board", bay="B1", lift=1, side="outer"),
        ),
        yaw_deg=121.0, formats=("json",), seed=101,
    ),
    ComplianceSite(
        name="big-8x4-10M", n_bays=8, n_lifts=4,
        changes=(
            _c("missing_platform", bay="B4", lift=2),
            _c("missing_member", kind="ledger", bay="B6", lift=3),
            _c("moved_upright", upright="U9", offset=0.3),
        ),
        resolution_deg=0.07, yaw_deg=64.0, offset=GRID, formats=("json",), seed=111,
        big=True,
    ),
)  # fmt: skip
"""The suite; names are unique."""

BY_NAME: dict[str, ComplianceSite] = {s.name: s for s in SITES}


def describe(site: ComplianceSite) -> str:
    """One line: the changes as ``defect(options)``."""
    return ", ".join(
        f"{c.defect}({', '.join(f'{k}={v}' for k, v in c.options.items())})" for c in site.changes
    )


if __name__ == "__main__":  # print the suite
    for s in SITES:
        print(json.dumps({"name": s.name, "changes": describe(s)}, ensure_ascii=False))
