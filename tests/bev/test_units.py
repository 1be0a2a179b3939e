"""Units of sampled sites: found where the truth bays are, judged as their defects say, and
never safe where the map does not show them."""

import numpy as np
import pytest

from scaffscan.bev import (
    BevParams,
    UnitStatus,
    detect_units,
    find_uprights,
    judge_units,
    render_bev,
    units_from_bays,
)
from scaffscan.geometry import RigidTransform


def _truth_status(sampled):
    """Each truth bay's expected verdict: unsafe where a platform was removed or the stair
    dropped, safe otherwise."""
    bad = {
        d["bay"]
        for d in sampled.truth.metadata.get("defects", [])
        if d["defect"] == "missing_platform"
    }
    has_stair = any(c.kind.value == "stair" for c in sampled.truth)
    out = {}
    for b in sampled.truth.bays:
        stair_gone = b.stair is not None and not has_stair
        out[b.id] = UnitStatus.UNSAFE if b.id in bad or stair_gone else UnitStatus.SAFE
    return out


def _match(units, bays):
    """Truth bay id -> the unit whose centre is within 0.3 m of the bay's centre."""
    out = {}
    for b in bays:
        d = [np.hypot(*(u.centre - b.centre[:2])) for u in units]
        if d and min(d) < 0.3:
            out[b.id] = units[int(np.argmin(d))]
    return out


def test_units_found_on_the_image_are_the_truth_bays_and_judged_right(two_bays_missing_platform):
    s = two_bays_missing_platform
    img = render_bev(s.xyz)
    units = judge_units(img, detect_units(img))
    assert len(units) == len(s.truth.bays)
    matched = _match(units, s.truth.bays)
    assert set(matched) == {b.id for b in s.truth.bays}
    want = _truth_status(s)
    assert UnitStatus.UNSAFE in want.values()
    assert UnitStatus.SAFE in want.values()
    assert {k: u.status for k, u in matched.items()} == want


def test_units_from_bays_give_the_same_verdicts(two_bays_missing_platform):
    s = two_bays_missing_platform
    img = render_bev(s.xyz)
    units = judge_units(img, units_from_bays(s.truth.bays))
    assert {u.bay: u.status for u in units} == _truth_status(s)
    unsafe = [u for u in units if u.status is UnitStatus.UNSAFE]
    assert "no deck nor stair" in unsafe[0].reason


def test_a_missing_stair_makes_the_stair_unit_unsafe(sampler):
    s = sampler(n_bays=1, n_lifts=2, drop_stair=True, rng=7)
    img = render_bev(s.xyz)
    units = judge_units(img, units_from_bays(s.truth.bays))
    got = {u.bay: u.status for u in units}
    stair_bay = next(b.id for b in s.truth.bays if b.stair is not None)
    assert got[stair_bay] is UnitStatus.UNSAFE
    assert got == _truth_status(s)


def test_a_one_bay_tower_is_found_and_judged(sampler):
    s = sampler(n_bays=1, n_lifts=1, stair=False, rng=8)
    img = render_bev(s.xyz)
    units = judge_units(img, detect_units(img))
    assert len(units) == 1
    assert np.hypot(*(units[0].centre - s.truth.bays[0].centre[:2])) < 0.1
    assert units[0].status is UnitStatus.SAFE


def test_a_yawed_site_is_found_on_its_own_grid(sampler):
    s = sampler(n_bays=2, n_lifts=1, rng=9)
    t = RigidTransform.from_yaw_deg(37.0, translation=(3.0, -2.0, 0.0))
    img = render_bev(t.apply(s.xyz))
    units = detect_units(img)
    moved = [b.transformed(t) for b in s.truth.bays]
    matched = _match(units, moved)
    assert len(matched) == len(moved)
    for b in moved:  # the corners too, within 5 cm (two pixels' noise)
        u = matched[b.id]
        d = np.hypot(*(u.corners[:, None, :] - b.corners[None, :, :2]).transpose(2, 0, 1))
        assert d.min(axis=1).max() < 0.05


def test_a_cut_map_leaves_the_cut_unit_not_observed_never_safe(sampler):
    s = sampler(n_bays=3, n_lifts=2, stair=False, rng=10)
    bays = sorted(s.truth.bays, key=lambda b: b.centre[0])
    cut_at = bays[-1].centre[0]  # the map ends half way along the last bay
    img = render_bev(s.xyz[s.xyz[:, 0] < cut_at])
    units = judge_units(img, units_from_bays(s.truth.bays))
    by_bay = {u.bay: u for u in units}
    assert by_bay[bays[-1].id].status is UnitStatus.NOT_OBSERVED
    assert all(by_bay[b.id].status is UnitStatus.SAFE for b in bays[:-1])


def test_a_map_cut_inside_a_bay_gives_that_bay_a_unit_found_on_the_image(sampler):
    s = sampler(n_bays=3, n_lifts=2, stair=False, rng=14)
    bays = sorted(s.truth.bays, key=lambda b: b.centre[0])
    cut_at = bays[-1].centre[0] + 0.6  # the last bay's far uprights are not mapped
    img = render_bev(s.xyz[s.xyz[:, 0] < cut_at])
    units = judge_units(img, detect_units(img))
    matched = _match(units, bays)
    assert set(matched) == {b.id for b in bays}
    assert len(units) == len(bays)
    assert matched[bays[-1].id].status is UnitStatus.NOT_OBSERVED
    assert matched[bays[-1].id].n_corners_seen == 2
    assert all(matched[b.id].status is UnitStatus.SAFE for b in bays[:-1])


def test_a_sheeted_bay_and_its_neighbours_are_units_found_on_the_image(sampler):
    # the sheets in the planes of the sheeted bay's columns hide its uprights' blobs
    s = sampler(n_bays=4, n_lifts=2, stair=False, sheeted_bays=("B2",), rng=15)
    img = render_bev(s.xyz)
    ups = find_uprights(img)
    xs = sorted({round(float(x), 2) for b in s.truth.bays for x in b.corners[:, 0]})
    assert len(ups) < 2 * len(xs)  # some uprights are not seen as poles
    units = judge_units(img, detect_units(img))
    matched = _match(units, s.truth.bays)
    assert set(matched) == {b.id for b in s.truth.bays}
    assert len(units) == len(s.truth.bays)
    for bay in ("B1", "B3", "B4"):
        assert matched[bay].status is UnitStatus.SAFE


def test_a_lift_the_map_does_not_show_is_not_observed(sampler):
    # nothing of the first bay above 3 m was mapped (sheeting, a blind spot)
    s = sampler(n_bays=2, n_lifts=2, stair=False, rng=11)
    b = s.truth.bays[0]
    lo, hi = b.corners[:, :2].min(0) - 0.2, b.corners[:, :2].max(0) + 0.2
    inside = ((s.xyz[:, :2] > lo) & (s.xyz[:, :2] < hi)).all(axis=1)
    img = render_bev(s.xyz[~(inside & (s.xyz[:, 2] > 3.0))])
    units = judge_units(img, units_from_bays(s.truth.bays))
    by_bay = {u.bay: u for u in units}
    assert by_bay[b.id].status is UnitStatus.NOT_OBSERVED
    assert by_bay[s.truth.bays[1].id].status is UnitStatus.SAFE


def test_the_background_alone_gives_no_unit():
    rng = np.random.default_rng(12)
    ground = np.column_stack([rng.uniform(-5, 5, (20000, 2)), rng.normal(0, 0.01, 20000)])
    person = np.column_stack([rng.normal([1, 1], 0.12, (3000, 2)), rng.uniform(0, 1.8, 3000)])
    wall = np.column_stack(
        [rng.uniform(-5, 5, 20000), np.full(20000, -2.0), rng.uniform(0, 6, 20000)]
    )
    img = render_bev(np.vstack([ground, person, wall]))
    assert len(find_uprights(img)) == 0
    assert detect_units(img) == ()


def test_levels_given_explicitly_are_used(sampler):
    s = sampler(n_bays=1, n_lifts=2, stair=False, rng=13)
    img = render_bev(s.xyz)
    units = detect_units(img)
    judged = judge_units(img, units, levels=[2.0, 4.0], params=BevParams())
    assert [round(lf.z, 1) for lf in judged[0].lifts] == [2.0, 4.0]
    assert judged[0].status is UnitStatus.SAFE


def test_params_are_checked():
    from scaffscan.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="resolution"):
        BevParams(resolution=-1.0)
