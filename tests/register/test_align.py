"""align_design: generate a design, move / perturb / scan it, recover the known transform."""

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.detect import level_cloud
from scaffscan.drawing import design_origin
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Component, ScaffoldModel, Tube
from scaffscan.pipeline import inspect
from scaffscan.register import (
    Alignment,
    AlignmentFailure,
    AlignParams,
    align_design,
    mirror_model,
    upright_positions,
)
from scaffscan.synth import build_site, generate_scaffold, scan_tls


def _design(**kw):
    truth = generate_scaffold(n_lifts=2, rng=1, **kw)
    return truth.transformed(RigidTransform(translation=-design_origin(truth)))


def _geometry(model):
    return np.concatenate(
        [c.shape.axis if isinstance(c.shape, Tube) else c.shape.corners for c in model]
    )


def _error(est, true, design):
    """Largest displacement (m) of the design's bounding-box corners, and the angle (deg)."""
    p = _geometry(design)
    lo, hi = p.min(axis=0), p.max(axis=0)
    g = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    corners = lo + g * (hi - lo)
    shift = np.linalg.norm(est.apply(corners) - true.apply(corners), axis=1).max()
    return float(shift), (true.inverse() @ est).angle_deg


def _jitter(model, rng, sigma=0.005):
    comps = []
    for c in model:
        if isinstance(c.shape, Tube):
            s, e = c.shape.start, c.shape.end
            c = replace(
                c,
                shape=replace(
                    c.shape, start=s + rng.normal(0, sigma, 3), end=e + rng.normal(0, sigma, 3)
                ),
            )
        comps.append(c)
    return model.with_components(comps)


def _crop(model, xmin, xmax):
    return model.with_components([c for c in model if xmin <= c.centre[0] <= xmax])


def _perturbed_as_built(design, T, rng):
    """The design moved by T with 5 mm jitter, a few components gone, spurious tubes added and
    one upright moved 0.3 m."""
    comps = list(_jitter(design, rng))
    drop = {c.id for c in comps if c.kind.value in {"ledger", "guardrail"}}
    drop = set(sorted(drop)[::7])
    comps = [c for c in comps if c.id not in drop]
    ups = [i for i, c in enumerate(comps) if c.kind.value == "upright"]
    k = ups[len(ups) // 2]
    sh = comps[k].shape
    comps[k] = replace(
        comps[k], shape=replace(sh, start=sh.start + [0.3, 0, 0], end=sh.end + [0.3, 0, 0])
    )
    for i in range(4):  # clutter: poles and boards' edges taken for tubes
        x, y = rng.uniform(-3, 12), rng.uniform(2, 5)
        comps.append(Component(f"X{i}", "upright", Tube([x, y, 0], [x, y, 2.5])))
        comps.append(Component(f"Y{i}", "ledger", Tube([x, y, 1.0], [x + 2, y + 0.5, 1.0])))
    return ScaffoldModel(comps, source="as_built").transformed(T)


@pytest.mark.parametrize("yaw", [0, 37, 90, 180, 271])
def test_recovers_any_yaw_with_outliers_and_a_moved_upright(yaw):
    rng = np.random.default_rng(yaw)
    design = _design(n_bays=3)
    T = RigidTransform.from_yaw_deg(yaw, translation=[835000.0, 817000.0, 12.0])
    as_built = _perturbed_as_built(design, T, rng)
    a = align_design(design, as_built, ground_z=12.0)
    assert isinstance(a, Alignment)
    assert a
    shift, angle = _error(a.transform, T, design)
    assert shift < 0.005
    assert angle < 0.05
    n_up = len(design.of_kind("upright"))
    assert a.n_design == n_up
    assert a.n_inliers == n_up - 1
    assert not a.mirrored
    assert not a.ambiguous
    assert a.warnings == ()
    assert a.rmse < 0.02
    assert a.member_rmse < 0.02


def test_mirrored_drawing_is_detected_only_where_the_scaffold_is_not_symmetric():
    rng = np.random.default_rng(5)
    T = RigidTransform.from_yaw_deg(20, translation=[3.0, -1.0, 0.0])
    design = _design(n_bays=3, stair=True)
    built = _jitter(mirror_model(design).transformed(T), rng)
    a = align_design(design, built)
    assert a.mirrored
    assert any("mirrored" in w for w in a.warnings)
    shift, angle = _error(a.transform, T, mirror_model(design))
    assert shift < 0.005
    assert angle < 0.05
    assert not align_design(design, built, allow_mirror=False).mirrored
    # a symmetric scaffold (no stair, symmetric braces) fits both ways: the proper one wins
    sym = _design(n_bays=3, stair=False)
    a = align_design(sym, _jitter(mirror_model(sym).transformed(T), rng))
    assert a
    assert not a.mirrored


def test_partial_scan_of_a_regular_grid_is_flagged_ambiguous():
    rng = np.random.default_rng(6)
    design = _design(n_bays=6, stair=False, braces=[])
    T = RigidTransform.from_yaw_deg(37, translation=[3.0, -1.0, 0.0])
    a = align_design(design, _jitter(_crop(design, 2.0, 8.4).transformed(T), rng))
    assert a
    assert a.ambiguous
    assert any("ambiguous" in w for w in a.warnings)


@pytest.mark.parametrize("part", [(-1.0, 6.3), pytest.param((6.0, 30.0), marks=pytest.mark.slow)])
def test_partial_scan_is_resolved_by_the_ends_and_the_stair(part):
    rng = np.random.default_rng(7)
    design = _design(n_bays=6, stair=True)
    T = RigidTransform.from_yaw_deg(37, translation=[3.0, -1.0, 0.0])
    a = align_design(design, _jitter(_crop(design, *part).transformed(T), rng))
    assert a
    assert not a.ambiguous
    shift, angle = _error(a.transform, T, design)
    assert shift < 0.01
    assert angle < 0.1


@pytest.mark.slow
def test_design_of_another_scaffold_does_not_fit():
    other = _design(n_bays=4, bay_length=3.07, bay_width=1.09, stair=False)
    a = align_design(other, _design(n_bays=3))
    assert isinstance(a, AlignmentFailure)
    assert not a
    assert a.reason == "no_overlap"
    assert a.n_inliers < 4
    assert "does not fit the scan" in a.message
    assert "of 10 design uprights" in a.message


def _scaled(model, f):
    comps = []
    for c in model.of_kind("upright", "ledger", "transom"):
        s = c.shape
        comps.append(replace(c, shape=replace(s, start=s.start * f, end=s.end * f)))
    return ScaffoldModel(comps, source="design")


@pytest.mark.parametrize(("factor", "unit"), [(1000.0, "mm"), (100.0, "cm"), (1 / 0.3048, "ft")])
def test_design_in_other_units_is_named(factor, unit):
    design = _design(n_bays=3)
    a = align_design(_scaled(design, factor), design)
    assert not a
    assert a.reason == "units"
    assert a.units == unit
    assert a.scale == pytest.approx(factor, rel=1e-3)
    assert f"--design-units {unit}" in a.message


def test_too_few_uprights():
    design = _design(n_bays=3)
    two = design.with_components(design.of_kind("upright")[:2])
    a = align_design(two, design)
    assert not a
    assert a.reason == "too_few_uprights"
    assert a.n_design == 2


def test_mirror_model_is_an_involution_keeping_ids():
    design = _design(n_bays=2, stair=True)
    m = mirror_model(design)
    assert [c.id for c in m] == [c.id for c in design]
    assert [b.id for b in m.bays] == [b.id for b in design.bays]
    np.testing.assert_allclose(_geometry(m)[:, 0], -_geometry(design)[:, 0])
    np.testing.assert_allclose(_geometry(mirror_model(m)), _geometry(design))


def test_to_dict_and_truthiness():
    design = _design(n_bays=2)
    d = align_design(design, design).to_dict()
    assert set(d) == {
        "transform",
        "rmse",
        "member_rmse",
        "n_inliers",
        "n_design_uprights",
        "n_scan_uprights",
        "mirrored",
        "ambiguous",
        "warnings",
    }
    np.testing.assert_allclose(d["transform"], np.eye(4), atol=1e-6)


# --- a real scan ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scanned():
    truth = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)
    cloud = scan_tls(build_site(truth, rng=1), angular_resolution_deg=0.2, rng=1)
    rep = inspect(cloud, rules=None)
    local_to_input = RigidTransform.from_matrix(rep.extra["frame"]["local_to_input"])
    as_built = rep.model.transformed(local_to_input.inverse())
    lev = level_cloud(cloud, rng=0)
    uprights = upright_positions(lev.cloud.select(lev.masks["scaffold"]), ground_z=lev.ground_z)
    origin = design_origin(truth)
    design = truth.transformed(RigidTransform(translation=-origin))
    true = local_to_input.inverse() @ RigidTransform(translation=origin)
    return design, as_built, uprights, lev.ground_z, true


@pytest.mark.slow
@pytest.mark.parametrize("yaw", [0, 37, 90, 180, 271])
def test_tls_scan_within_1_cm_and_0_1_degree(scanned, yaw):
    design, as_built, uprights, ground_z, true = scanned
    R = RigidTransform.from_yaw_deg(yaw, translation=[835000.0, 817000.0, 0.0])
    ups = uprights @ R.rotation[:2, :2].T + R.translation[:2]
    a = align_design(design, as_built.transformed(R), uprights=ups, ground_z=ground_z)
    assert a
    assert not a.mirrored
    assert not a.ambiguous
    shift, angle = _error(a.transform, R @ true, design)
    assert shift < 0.01
    assert angle < 0.1
    assert a.n_inliers == a.n_design == len(design.of_kind("upright"))


@pytest.mark.slow
def test_tls_scan_of_a_mirrored_drawing(scanned):
    design, as_built, uprights, ground_z, true = scanned
    a = align_design(mirror_model(design), as_built, uprights=uprights, ground_z=ground_z)
    assert a
    assert a.mirrored
    shift, angle = _error(a.transform, true, design)
    assert shift < 0.01
    assert angle < 0.1


def test_uprights_in_pieces_count_once():
    design = _design(n_bays=3)
    comps = []
    for c in design:
        if c.kind.value == "upright":  # one upright per lift, as some drawings have them
            s = c.shape
            mid = (s.start + s.end) / 2
            comps.append(replace(c, shape=replace(s, end=mid)))
            comps.append(replace(c, id=c.id + "b", shape=replace(s, start=mid)))
        else:
            comps.append(c)
    split = design.with_components(comps)
    T = RigidTransform.from_yaw_deg(50, translation=[3.0, -1.0, 0.0])
    a = align_design(split, _jitter(split.transformed(T), np.random.default_rng(8)))
    assert a.n_design == a.n_inliers == len(design.of_kind("upright"))
    shift, angle = _error(a.transform, T, design)
    assert shift < 0.005
    assert angle < 0.05


def test_a_300_component_design_aligns_at_site_grid_coordinates():
    truth = generate_scaffold(n_bays=8, n_lifts=4, stair=True, rng=2)
    design = truth.transformed(RigidTransform(translation=-design_origin(truth)))
    assert len(design) >= 300
    T = RigidTransform.from_yaw_deg(123, translation=[835000.0, 817000.0, 0.0])
    as_built = _perturbed_as_built(design, T, np.random.default_rng(9))
    # (its speed is measured by benchmarks/bench_compliance.py, not here)
    a = align_design(design, as_built)
    shift, angle = _error(a.transform, T, design)
    assert shift < 0.005
    assert angle < 0.05


# --- the parameter object ---------------------------------------------------------------------


def test_default_params_are_the_defaults_and_a_changed_field_changes_the_outcome():
    rng = np.random.default_rng(10)
    design = _design(n_bays=3)
    T = RigidTransform.from_yaw_deg(37, translation=[3.0, -1.0, 0.0])
    as_built = _jitter(design.transformed(T), rng, sigma=0.01)
    default = align_design(design, as_built)
    assert default
    assert align_design(design, as_built, params=AlignParams()).to_dict() == default.to_dict()
    # the ICP's gates reach its refinement: one wide iteration leaves a larger residual
    one_gate = align_design(design, as_built, params=AlignParams(gates=(0.2,)))
    assert one_gate
    assert one_gate.member_rmse != default.member_rmse
    # the uprights a design needs reach the first check
    n_up = len(design.of_kind("upright"))
    few = align_design(design, as_built, params=AlignParams(min_uprights=n_up + 1))
    assert not few
    assert few.reason == "too_few_uprights"
    assert f"at least {n_up + 1} needed" in few.message


def test_bad_params_are_refused():
    design = _design(n_bays=2)
    with pytest.raises(InvalidInputError, match="n_refine"):
        AlignParams(n_refine=0)
    with pytest.raises(InvalidInputError, match="gates"):
        AlignParams(gates=())
    with pytest.raises(InvalidInputError, match="AlignParams"):
        align_design(design, design, params={"n_refine": 3})  # type: ignore[arg-type]
