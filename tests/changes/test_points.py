"""Change detection with the scans' points: a simulated scaffold scanned twice (the later scan
turned and shifted), the models its truth with one component left out as a detector misses
one, or the scaffold itself altered (a rail taken off, a ledger re-set); the points must tell
a detector's miss from a removal, find a moved tube, and refuse an unshown addition."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from scaffscan.changes import ChangeParams, Changes, ScanPoints, compare_reports
from scaffscan.cloud import PointCloud
from scaffscan.geometry import RigidTransform
from scaffscan.io import write_cloud, write_report
from scaffscan.model import Component, ComponentKind, InputInfo, Report, ScaffoldModel, Tube
from scaffscan.synth import build_site, default_stations, generate_scaffold, scan_tls

YAW, SHIFT = 30.0, (2.0, -1.0, 0.0)
"""Where the later scan lies: turned and shifted from the earlier one's frame."""


@dataclass
class Visit:
    model: ScaffoldModel  # the truth, in the scan's frame
    cloud: PointCloud
    stations: np.ndarray


def _visit(model: ScaffoldModel, seed: int, T: RigidTransform) -> Visit:
    site = build_site(model, clutter=False, people=False, rng=seed)
    heads = default_stations(site, lift_station=False)
    cloud = scan_tls(site, stations=heads, angular_resolution_deg=0.25, rng=seed)
    return Visit(model.transformed(T), cloud.transformed(T), T.apply(heads))


def _scan(v: Visit, model: ScaffoldModel, *, stations: bool = True) -> ScanPoints:
    return ScanPoints.from_cloud(v.cloud, model, stations=v.stations if stations else None)


def _without(model: ScaffoldModel, cid: str) -> ScaffoldModel:
    return replace(model, components=tuple(c for c in model.components if c.id != cid))


def _one(model: ScaffoldModel, kind: ComponentKind, *, side: str | None = None) -> Component:
    """The first component of ``kind`` (on ``side``) above the ground lift."""
    return next(
        c
        for c in model.components
        if c.kind == kind and c.centre[2] > 0.3 and (side is None or c.attrs.get("side") == side)
    )


@pytest.fixture(scope="module")
def scaffold() -> ScaffoldModel:
    return generate_scaffold(n_bays=1, n_lifts=1, stair=False, rng=3)


@pytest.fixture(scope="module")
def visits(scaffold: ScaffoldModel) -> tuple[Visit, Visit]:
    later = RigidTransform.from_yaw_deg(YAW, translation=SHIFT)
    return _visit(scaffold, 11, RigidTransform()), _visit(scaffold, 12, later)


def _by(ch: Changes) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for c in ch.changes:
        out.setdefault(c.change, set()).add(str(c.old_id or c.new_id))
    return out


@pytest.mark.slow
def _with_points(old: Visit, new: Visit, new_model: ScaffoldModel) -> object:
    """The changes from the old visit's report to ``new_model``, judged with both scans'
    points."""
    return compare_reports(
        Report(old.model),
        Report(new_model),
        old_scan=_scan(old, old.model),
        new_scan=_scan(new, new_model),
    )


def test_a_detectors_miss_is_no_change(visits: tuple[Visit, Visit]) -> None:
    old, new = visits
    rail = _one(new.model, ComponentKind.GUARDRAIL, side="outer")
    new_model = _without(new.model, rail.id)  # the new detector missed it
    with_points = _with_points(old, new, new_model)
    assert isinstance(with_points, Changes)
    assert not with_points.changes
    assert with_points.evidence["n_confirmed"] == 1
    assert with_points.evidence["new"] == "points+stations"
    # on the reports alone the same pair shows a change
    alone = compare_reports(Report(old.model), Report(new_model))
    assert isinstance(alone, Changes)
    assert rail.id in _by(alone).get("removed", set()) | _by(alone).get("not_observed", set())
    assert alone.evidence["notes"]


@pytest.mark.slow
def test_a_rail_taken_off_is_removed_by_the_beams_through_it(
    scaffold: ScaffoldModel, visits: tuple[Visit, Visit]
) -> None:
    old = visits[0]
    rail = _one(scaffold, ComponentKind.GUARDRAIL, side="outer")
    later = _without(scaffold, rail.id)
    new = _visit(later, 12, RigidTransform.from_yaw_deg(YAW, translation=SHIFT))
    ch = compare_reports(
        Report(old.model),
        Report(new.model),
        old_scan=_scan(old, old.model),
        new_scan=_scan(new, new.model),
    )
    assert isinstance(ch, Changes)
    assert _by(ch) == {"removed": {rail.id}}
    (c,) = ch.changes
    assert c.deviation["basis"] == "points+stations"
    assert c.deviation["points_why"] == "beams_through"
    # located at the rail's old place in the new frame
    want = RigidTransform.from_yaw_deg(YAW, translation=SHIFT).apply(rail.centre[None])[0]
    assert np.linalg.norm(c.location - want) < 0.05
    # without the stations the new points cannot rule the place out: the reports decide
    blind = compare_reports(
        Report(old.model),
        Report(new.model),
        old_scan=_scan(old, old.model),
        new_scan=_scan(new, new.model, stations=False),
    )
    assert isinstance(blind, Changes)
    assert [c.deviation["basis"] for c in blind.changes] == ["model"]


@pytest.mark.slow
def test_a_ledger_reset_higher_is_found_moved_in_the_points(scaffold: ScaffoldModel) -> None:
    ledger = _one(scaffold, ComponentKind.LEDGER, side="outer")
    s = ledger.shape
    assert isinstance(s, Tube)
    rise = np.array([0.0, 0.0, 0.15])
    moved = replace(ledger, shape=replace(s, start=s.start + rise, end=s.end + rise))
    later = replace(
        scaffold, components=tuple(moved if c.id == ledger.id else c for c in scaffold.components)
    )
    T = RigidTransform.from_yaw_deg(YAW, translation=SHIFT)
    old = _visit(scaffold, 11, RigidTransform())
    new = _visit(later, 12, T)
    new_model = _without(new.model, ledger.id)  # the new detector did not find it
    ch = _with_points(old, new, new_model)
    assert isinstance(ch, Changes)
    assert _by(ch) == {"moved": {ledger.id}}
    (c,) = ch.changes
    assert c.deviation["distance"] == pytest.approx(0.15, abs=0.01)
    assert c.deviation["found_in"] == "points"
    assert np.linalg.norm(c.location - T.apply(moved.centre[None])[0]) < 0.02


@pytest.mark.slow
def test_an_addition_its_own_points_do_not_show_is_no_change(
    visits: tuple[Visit, Visit],
) -> None:
    old, new = visits
    ghost = Component(
        id="G99",
        kind=ComponentKind.GUARDRAIL,
        shape=Tube(start=[0.0, -3.0, 1.0], end=[2.0, -3.0, 1.0]),
    ).transformed(RigidTransform.from_yaw_deg(YAW, translation=SHIFT))
    new_model = replace(new.model, components=(*new.model.components, ghost))
    ch = _with_points(old, new, new_model)
    assert isinstance(ch, Changes)
    assert "G99" not in {c.new_id for c in ch.changes if c.change == "added"}


@pytest.mark.slow
def test_diff_reads_the_scans_the_reports_name(tmp_path: Path, visits: tuple[Visit, Visit]) -> None:
    from scaffscan import pipeline

    old, new = visits
    rail = _one(new.model, ComponentKind.GUARDRAIL, side="outer")
    new_model = _without(new.model, rail.id)
    for name, v, model in (("old", old, old.model), ("new", new, new_model)):
        write_cloud(v.cloud, tmp_path / f"{name}.laz")
        np.savetxt(tmp_path / f"{name}.stations.txt", v.stations)
        info = InputInfo(path=f"{name}.laz", format="laz", n_points=len(v.cloud))
        write_report(Report(model, input=info), tmp_path / f"{name}.json")
    ch = pipeline.diff(tmp_path / "old.json", tmp_path / "new.json")
    assert not ch.changes
    assert (ch.evidence["old"], ch.evidence["new"]) == ("points+stations", "points+stations")
    # the new scan gone: its side judged on the reports, and said so
    (tmp_path / "new.laz").unlink()
    ch = pipeline.diff(tmp_path / "old.json", tmp_path / "new.json")
    assert ch.evidence["new"] == "model"
    assert any("new.laz was not found" in n for n in ch.evidence["notes"])


def test_point_params_are_validated() -> None:
    with pytest.raises(ValueError, match="max_shown"):
        ChangeParams(max_shown=0.5, min_shown=0.3)
    with pytest.raises(ValueError, match="min_through"):
        ChangeParams(min_through=1.5)
