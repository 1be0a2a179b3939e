"""detect_bays on roles from perturbed truth tubes: bays, corners, lifts, members' bays."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scaffscan.detect import BayParams, assign_roles, detect_bays
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Component, ComponentKind, Tube


def _roles_helpers() -> Any:
    """The perturbation helpers of test_roles.py (test modules cannot import each other)."""
    name = "_scaffscan_detect_test_roles"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            name, Path(__file__).with_name("test_roles.py")
        )
        assert spec is not None
        assert spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


H = _roles_helpers()


def match_bays(got: tuple[Bay, ...], want: tuple[Bay, ...]) -> dict[str, str]:
    """Detected bay id -> the truth bay id whose centre is nearest."""
    centres = np.array([b.centre[:2] for b in want])
    return {
        b.id: want[int(np.argmin(np.linalg.norm(centres - b.centre[:2], axis=1)))].id for b in got
    }


def corner_error(got: Bay, want: Bay) -> float:
    """Largest distance from a detected corner to the nearest truth corner, metres."""
    d = np.linalg.norm(got.corners[:, None, :] - want.corners[None, :, :], axis=2)
    return float(d.min(axis=1).max())


def run(
    k: int, defects: tuple[str, ...] = (), **kw: Any
) -> tuple[Any, tuple[Bay, ...], list[Component]]:
    p = H.perturbed(H.site(k, defects), **kw)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    bays, comps = detect_bays(comps)
    return p, bays, comps


@pytest.mark.parametrize(("k", "defects"), H.CASES)
def test_bays_corners_lifts_and_members_match_truth(k: int, defects: tuple[str, ...]) -> None:
    p, bays, comps = run(k, defects, rng=k + 7 * len(defects))
    truth = p.truth
    assert bays
    assert len(bays) == len(truth.bays)
    name = match_bays(bays, truth.bays)
    assert sorted(name.values()) == sorted(b.id for b in truth.bays)
    for b in bays:
        t = truth.bay(name[b.id])
        assert corner_error(b, t) < 0.02
        assert [lf.lift for lf in b.lifts] == [lf.lift for lf in t.lifts]
        assert np.allclose([lf.z for lf in b.lifts], [lf.z for lf in t.lifts], atol=0.02)
        assert b.stair is None
        assert all(lf.platform is None for lf in b.lifts)
    # bays numbered along the façade, corners inner first
    along = np.array([b.centre[:2] for b in bays])
    step = np.diff(along, axis=0)
    assert np.all(step @ step[0] > 0) if len(bays) > 1 else True
    want = H.member_keys(c for c in truth.components if c.id not in p.dropped)
    assert H.member_keys(comps, name) == want


def test_a_single_bay() -> None:
    from scaffscan.synth import generate_scaffold

    m = generate_scaffold(n_bays=1, n_lifts=2, stair=False)
    p = H.perturbed(m, rng=2, drop=0.0)
    bays, _ = detect_bays(assign_roles(p.tubes, cloud=p.xyz))
    assert len(bays) == 1
    assert corner_error(bays[0], p.truth.bays[0]) < 0.02
    assert len(bays[0].uprights) == 4
    assert all(bays[0].uprights)


def test_an_oversized_bay_is_one_long_bay() -> None:
    from scaffscan.synth import generate_scaffold, inject_defect

    m = inject_defect(
        generate_scaffold(n_bays=3, n_lifts=1, stair=False), "oversized_bay", bay="B2", length=3.6
    )
    p = H.perturbed(m, rng=6, yaw_deg=0.0)
    bays, _ = detect_bays(assign_roles(p.tubes, cloud=p.xyz))
    assert [round(b.length, 1) for b in bays] == [2.1, 3.6, 2.1]


def test_a_bay_with_a_missing_upright_is_reported_with_an_empty_slot() -> None:
    from scaffscan.synth import generate_scaffold

    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False)
    gone = m.bays[1].uprights[2]  # outer upright shared by B2 and B3
    m = m.with_components(c for c in m.components if c.id != gone)
    p = H.perturbed(m, rng=8, drop=0.0, yaw_deg=30.0)
    bays, _ = detect_bays(assign_roles(p.tubes, cloud=p.xyz))
    assert len(bays) == 3
    name = match_bays(bays, p.truth.bays)
    for b in bays:
        assert corner_error(b, p.truth.bay(name[b.id])) < 0.03
    assert [b.uprights.count("") for b in bays] == [0, 1, 1]


def test_no_frame_at_a_missing_corner_means_no_bay() -> None:
    # three uprights and nothing else: the fourth corner is not shown by any member
    ups = [
        Component(f"U{i}", ComponentKind.UPRIGHT, Tube([x, y, 0.15], [x, y, 4.0]))
        for i, (x, y) in enumerate([(0, 0.3), (2.07, 0.3), (0, 1.03)])
    ]
    assert detect_bays(ups)[0] == ()
    ledger = Component(
        "L1", ComponentKind.LEDGER, Tube([0, 1.03, 1.976], [2.07, 1.03, 1.976]), lift=1
    )
    bays, comps = detect_bays([*ups, ledger])
    assert len(bays) == 1
    assert bays[0].uprights.count("") == 1
    assert comps[-1].bay == "B1"
    assert [(lf.lift, round(lf.z, 3)) for lf in bays[0].lifts] == [(1, 2.0)]


def _uprights(feet: list[tuple[float, float]], *, z0: float = 0.15) -> list[Component]:
    return [
        Component(f"U{i}", ComponentKind.UPRIGHT, Tube([x, y, z0], [x, y, 4.0]))
        for i, (x, y) in enumerate(feet)
    ]


def test_bay_params_side_share_decides_a_skewed_bay() -> None:
    # opposite sides 2.07 and 2.16 m: 9 cm apart, more than side_tolerance (6 cm) but within
    # side_share (5 %) of a side; corner angles 7 degrees off square
    ups = _uprights([(0, 0.3), (2.07, 0.3), (2.16, 1.03), (0, 1.03)])
    assert len(detect_bays(ups)[0]) == 1
    assert len(detect_bays(ups, params=BayParams())[0]) == 1
    assert detect_bays(ups, params=BayParams(side_share=0.01))[0] == ()


def test_bay_params_foot_on_ground_decides_a_base() -> None:
    # uprights standing 0.4 m up, one leaning: its base is its own low end within
    # foot_on_ground of the ground (0.5 m), else its axis extended to the ground
    ups = _uprights([(0, 0.3), (0, 1.03), (2.07, 1.03)], z0=0.4)
    ups.append(Component("U3", ComponentKind.UPRIGHT, Tube([2.07, 0.3, 0.4], [2.3, 0.3, 4.0])))
    (own,), _ = detect_bays(ups)
    (extended,), _ = detect_bays(ups, params=BayParams(foot_on_ground=0.3))
    d_own = np.linalg.norm(own.corners[:, :2] - [2.07, 0.3], axis=1).min()
    d_ext = np.linalg.norm(extended.corners[:, :2] - [2.07, 0.3], axis=1).min()
    assert d_own < 1e-9
    assert d_ext > 0.02
    with pytest.raises(InvalidInputError, match="side_share"):
        BayParams(side_share=2.0)
    with pytest.raises(InvalidInputError, match="BayParams"):
        detect_bays(ups, params=0.5)  # type: ignore[arg-type]


def test_a_near_plumb_part_seen_high_up_stands_under_its_low_end() -> None:
    # a standard seen only from 1.77 m up, its fit 0.9 degrees off plumb (5 cm over 3.26 m):
    # carried down to the ground its base is 6.7 cm off the frame's line and the bay is lost;
    # under its low end (4 cm off) the bay stands; a lean beyond near_plumb_deg is followed
    ups = _uprights([(0, 0.3), (2.07, 0.3), (2.07, 1.03)])
    ups.append(Component("U9", ComponentKind.UPRIGHT, Tube([0.0, 1.07, 1.77], [0.0, 1.02, 5.03])))
    (bay,), _ = detect_bays(ups)
    assert np.linalg.norm(bay.corners[:, :2] - [0.0, 1.07], axis=1).min() < 1e-9
    assert detect_bays(ups, params=BayParams(near_plumb_deg=0.5))[0] == ()


def test_out_of_plumb_uprights_keep_their_feet() -> None:
    from scaffscan.synth import generate_scaffold, inject_defect

    m = generate_scaffold(n_bays=2, n_lifts=2, stair=False)
    for j, uid in enumerate(m.bays[0].uprights[:2]):
        m = inject_defect(m, "upright_out_of_plumb", upright=uid, tilt_deg=6.0, rng=j)
    p = H.perturbed(m, rng=1, yaw_deg=0.0)
    bays, _ = detect_bays(assign_roles(p.tubes, cloud=p.xyz))
    assert len(bays) == 2
    for b, t in zip(bays, p.truth.bays, strict=True):
        assert corner_error(b, t) < 0.02


def test_collinear_or_too_few_uprights_give_no_bay() -> None:
    ups = [
        Component(f"U{i}", ComponentKind.UPRIGHT, Tube([x, 0.3, 0.15], [x, 0.3, 4.0]))
        for i, x in enumerate([0.0, 2.07, 4.14])
    ]
    assert detect_bays(ups)[0] == ()
    assert detect_bays(ups[:2])[0] == ()
    with pytest.raises(InvalidInputError, match="Component"):
        detect_bays([Tube([0, 0, 0], [0, 0, 1])])  # type: ignore[list-item]


@pytest.mark.slow
def test_many_bays() -> None:
    from scaffscan.synth import generate_scaffold

    m = generate_scaffold(n_bays=30, n_lifts=6, stair=False)
    p = H.perturbed(m, rng=3)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    bays, _ = detect_bays(comps)
    assert len(bays) == 30


def _with_deck_edges(p: Any, *, y_in: float = 0.08, z_up: tuple[float, ...] = (0.04, 0.15)) -> Any:
    """``p`` plus tubes fitted to the outer deck edge and toe-board beside each lift-1 ledger."""
    from scaffscan.detect import TubeFit

    gen = np.random.default_rng(0)
    inv = p.transform.inverse()
    tubes, clouds, n0 = list(p.tubes), [p.xyz], len(p.xyz)
    for c in p.truth.components:
        if c.kind is not ComponentKind.LEDGER or c.lift != 1 or c.attrs["side"] != "outer":
            continue
        s, e = inv.apply(np.stack([c.shape.start, c.shape.end]))
        for dz in z_up:
            a = s + np.array([0.0, -y_in + dz / 4, dz])
            b = e + np.array([0.0, -y_in + dz / 4, dz])
            t = gen.uniform(0, 1, (300, 1))
            pts = p.transform.apply(a + t * (b - a) + gen.normal(0, 0.002, (300, 3)))
            a2, b2 = p.transform.apply(np.stack([a, b]))
            tubes.append(
                TubeFit(Tube(a2, b2, diameter=0.05), np.arange(n0, n0 + 300), 0.004, 20, 20)
            )
            clouds.append(pts)
            n0 += 300
    return tubes, np.concatenate(clouds)


def test_an_eight_bay_run_with_an_oversized_bay_and_deck_edges_gives_the_truth_bays() -> None:
    # tubes fitted to the deck's outer edge and the toe-board, a few cm inside and above the
    # outer ledgers, neither make a lift of their own nor replace the ledgers
    from scaffscan.synth import generate_scaffold, inject_defect

    m = generate_scaffold(n_bays=8, n_lifts=1, stair=True, rng=0)
    m = inject_defect(m, "oversized_bay", bay="B4", length=3.7)
    p = H.perturbed(m, rng=5, drop=0.0, n_false=0)
    tubes, xyz = _with_deck_edges(p)
    comps = assign_roles(tubes, cloud=xyz)
    bays, comps = detect_bays(comps)
    assert len(bays) == len(p.truth.bays) == 9
    name = match_bays(bays, p.truth.bays)
    assert sorted(name.values()) == sorted(b.id for b in p.truth.bays)
    for b in bays:
        assert corner_error(b, p.truth.bay(name[b.id])) < 0.02
        assert [lf.lift for lf in b.lifts] == [1]  # one deck level: one platform per bay
        assert abs(b.lifts[0].z - 2.0) < 0.02
    assert {c.lift for c in comps if c.kind is ComponentKind.LEDGER} == {0, 1}
    want = H.member_keys(c for c in p.truth.components if c.kind is ComponentKind.LEDGER)
    assert H.member_keys((c for c in comps if c.kind is ComponentKind.LEDGER), name) == want
    truth_outer = [c for c in p.truth.components if c.kind is ComponentKind.LEDGER and c.lift == 1]
    for c in comps:
        if c.kind is ComponentKind.LEDGER and c.lift == 1:
            d = [np.linalg.norm(t.shape.centre - c.shape.centre) for t in truth_outer]
            assert min(d) < 0.02  # on the ledger's own line, not the deck edge's


def test_a_lift_whose_ledgers_were_missed_comes_from_the_run_and_the_guardrails() -> None:
    from scaffscan.synth import generate_scaffold

    m = generate_scaffold(n_bays=3, n_lifts=3, stair=False, rng=2)
    x_end = float(m.bays[2].corners[1, 0])
    # lift 1: only B3's ledgers and the end transom seen; B2 keeps its guardrails, B1 has none
    gone = {
        c.id
        for c in m.components
        if c.lift == 1
        and (
            (c.kind is ComponentKind.LEDGER and c.bay in ("B1", "B2"))
            or (c.kind is ComponentKind.TRANSOM and abs(c.centre[0] - x_end) > 0.1)
            or (c.kind is ComponentKind.GUARDRAIL and c.bay == "B1")
        )
    }
    m = m.with_components(c for c in m.components if c.id not in gone)
    p = H.perturbed(m, rng=4, drop=0.0, cut=0.0, merge=0.0, n_false=0, yaw_deg=40.0)
    bays, _ = detect_bays(assign_roles(p.tubes, cloud=p.xyz))
    lifts = {b.id: [lf.lift for lf in b.lifts] for b in bays}
    assert lifts == {"B1": [2, 3], "B2": [1, 2, 3], "B3": [1, 2, 3]}
    for b in bays:
        for lf in b.lifts:
            assert abs(lf.z - 2.0 * lf.lift) < 0.02
