"""detect_bays on roles from perturbed truth tubes: bays, corners, lifts, members' bays."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scaffscan.detect import assign_roles, detect_bays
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


def test_speed_on_many_bays() -> None:
    import time

    from scaffscan.synth import generate_scaffold

    m = generate_scaffold(n_bays=30, n_lifts=6, stair=False)
    p = H.perturbed(m, rng=3)
    t0 = time.perf_counter()
    comps = assign_roles(p.tubes, cloud=p.xyz)
    bays, _ = detect_bays(comps)
    assert time.perf_counter() - t0 < 5.0
    assert len(bays) == 30
