"""check_compliance on simulated terrestrial scans run through the pipeline (evidence logic)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.compliance import Compliance, Verdict, check_compliance
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel
from scaffscan.pipeline import inspect
from scaffscan.synth import build_site, generate_scaffold, scan_tls


@dataclass(frozen=True)
class Scene:
    design: ScaffoldModel  # local frame
    as_built: ScaffoldModel  # local frame
    cloud: PointCloud  # levelled
    component: np.ndarray  # per point: index into the truth model, -1 background


def _scene(sheeted: tuple[str, ...] = ()) -> Scene:
    truth = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)
    cloud = scan_tls(
        build_site(truth, rng=1, sheeted_bays=list(sheeted)), angular_resolution_deg=0.12, rng=1
    )
    rep = inspect(cloud, rules=None)
    to_local = RigidTransform.from_matrix(rep.extra["frame"]["local_to_input"]).inverse()
    return Scene(
        truth.transformed(to_local),
        rep.model.transformed(to_local),
        PointCloud(to_local.apply(cloud.xyz)),
        np.asarray(cloud["component"]),
    )


@pytest.fixture(scope="module")
def open_scene() -> Scene:
    return _scene()


@pytest.fixture(scope="module")
def clean(open_scene: Scene) -> Compliance:
    return check_compliance(open_scene.design, open_scene.as_built, open_scene.cloud)


@pytest.mark.slow
def test_clean_scan_has_no_false_missing_and_nothing_extra(clean: Compliance) -> None:
    assert not clean.of_status(Verdict.MISSING), [i.message for i in clean.of_status("missing")]
    assert not clean.of_status(Verdict.EXTRA)
    present = clean.of_status(Verdict.PRESENT)
    assert len(present) >= 0.85 * len(clean.items)
    # every present item has a matched as-built component (with points)
    assert all(i.as_built is not None for i in present)


@pytest.mark.slow
def test_transoms_under_the_decks_are_not_missing(clean: Compliance) -> None:
    unresolved = [i for i in clean.items if i.kind.value == "transom" and i.as_built is None]
    assert unresolved  # the detector misses some transoms flush under the planks
    for item in unresolved:
        assert item.status is Verdict.NOT_OBSERVED
        # the deck lies against its place, points lie there, or the deck beside it was barely
        # seen: no evidence of absence
        ev = item.evidence
        shared = ev["shared_pieces"] > 0.7 * (ev["place_pieces"] + ev["shared_pieces"])
        hidden = ev["neighbour_coverage"] < 0.4
        assert shared or hidden or ev["place_coverage"] > 0.08, item.message


@pytest.mark.slow
def test_removed_rail_in_open_view_is_missing(open_scene: Scene, clean: Compliance) -> None:
    target = "G2"  # top rail, outer side of bay B2, lift 1
    built_id = clean.by_design[target].as_built
    assert built_id is not None
    idx = open_scene.design.index_of(target)
    keep = open_scene.component != idx
    as_built = ScaffoldModel([c for c in open_scene.as_built if c.id != built_id])
    result = check_compliance(open_scene.design, as_built, open_scene.cloud.select(keep))
    item = result.by_design[target]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["place_coverage"] <= 0.08
    assert item.evidence["surround_coverage"] >= 0.4


@pytest.mark.slow
def test_sheeted_bay_is_not_observed() -> None:
    scene = _scene(sheeted=("B2",))
    result = check_compliance(scene.design, scene.as_built, scene.cloud)
    b2 = [i for i in result.items if i.bay == "B2"]
    assert len(b2) >= 10
    for item in b2:
        assert item.status not in (Verdict.MISSING, Verdict.PRESENT), item.message
    assert not result.of_status(Verdict.MISSING), [i.message for i in result.of_status("missing")]
