"""assign_roles on truth tubes perturbed to look like detections, and on a real simulated scan.

The helpers here (``perturbed``, ``role_accuracy``, ``member_keys``) are also loaded by
test_bays.py.
"""

from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import FrozenInstanceError, dataclass
from typing import Any

import numpy as np
import pytest

from scaffscan.detect import RoleParams, TubeFit, assign_roles
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import TUBE_KINDS, Component, ComponentKind, ScaffoldModel, Tube
from scaffscan.synth import generate_scaffold, inject_defect

PER_BAY = (ComponentKind.LEDGER, ComponentKind.GUARDRAIL, ComponentKind.BRACE)


@dataclass
class Perturbed:
    """Detections made from truth: tubes, their truth kinds/ids, a cloud of their points."""

    tubes: list[TubeFit]
    kinds: list[ComponentKind | None]  # None for a false tube
    truth_ids: list[tuple[str, ...]]
    xyz: np.ndarray
    truth: ScaffoldModel  # moved by ``transform``
    transform: RigidTransform
    dropped: set[str]  # truth members with no tube at all


def _yaw(deg: float, offset: tuple[float, float] = (0.0, 0.0)) -> RigidTransform:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return RigidTransform(rot, np.array([offset[0], offset[1], 0.0]))


def _tilted(d: np.ndarray, rng: np.random.Generator, max_deg: float) -> np.ndarray:
    """``d`` turned by a random angle up to ``max_deg`` about a random perpendicular axis."""
    u = d / np.linalg.norm(d)
    p = np.cross(u, rng.normal(size=3))
    p /= np.linalg.norm(p)
    ang = np.radians(rng.uniform(0, max_deg))
    return np.asarray(np.linalg.norm(d) * (np.cos(ang) * u + np.sin(ang) * p))


def _surface(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, per_m: float) -> np.ndarray:
    d = b - a
    n = max(3, int(per_m * np.linalg.norm(d)))
    u = d / np.linalg.norm(d)
    p = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
    p /= np.linalg.norm(p)
    q = np.cross(u, p)
    t = rng.uniform(0, 1, n)[:, None]
    phi = rng.uniform(0, 2 * np.pi, n)[:, None]
    r = 0.0483 / 2 + rng.normal(0, 0.002, (n, 1))
    return np.asarray(a + t * d + r * (np.cos(phi) * p + np.sin(phi) * q))


def perturbed(
    model: ScaffoldModel,
    *,
    rng: int,
    yaw_deg: float | None = None,
    drop: float = 0.05,
    cut: float = 0.1,
    merge: float = 0.15,
    n_false: int = 4,
    bridge: bool = False,
) -> Perturbed:
    """Truth tubes with detector-like faults: noise, drops, cuts, merges, false tubes, yaw.

    ``bridge`` adds one ledger line fitted across three bays whose middle ledger is absent (its
    points cover the two outer bays only).
    """
    gen = np.random.default_rng(rng)
    yaw = float(gen.uniform(0, 360)) if yaw_deg is None else yaw_deg
    tf = _yaw(yaw, offset=(float(gen.uniform(-3, 3)), float(gen.uniform(-3, 3))))
    comps = [c for c in model.components if c.kind in TUBE_KINDS]
    segs: list[tuple[np.ndarray, np.ndarray, ComponentKind | None, tuple[str, ...], list[Any]]] = []
    used: set[str] = set()
    dropped: set[str] = set()
    if bridge:
        lines: dict[tuple[Any, ...], list[Component]] = {}
        for c in comps:
            if c.kind is ComponentKind.LEDGER and c.lift == 1:
                lines.setdefault((c.attrs["side"],), []).append(c)
        row = sorted(lines[("inner",)], key=lambda c: float(c.centre[0]))
        if len(row) >= 3:
            a, m_, b = row[:3]
            ends = [a.shape.start, b.shape.end]  # type: ignore[union-attr]
            pieces = [(a.shape.start, a.shape.end), (b.shape.start, b.shape.end)]  # type: ignore[union-attr]
            segs.append((ends[0], ends[1], ComponentKind.LEDGER, (a.id, b.id), pieces))
            used |= {a.id, m_.id, b.id}
            dropped.add(m_.id)
    # collinear neighbours to merge: same kind, lift, side, rail, consecutive bays
    line_of: dict[tuple[Any, ...], list[Component]] = {}
    for c in comps:
        if c.kind in (ComponentKind.LEDGER, ComponentKind.GUARDRAIL) and c.attrs.get("side") in (
            "inner",
            "outer",
        ):
            key = (c.kind, c.lift, c.attrs["side"], c.attrs.get("rail"))
            line_of.setdefault(key, []).append(c)
    for row in line_of.values():
        row.sort(key=lambda c: float(c.centre[0]))
        for a, b in itertools.pairwise(row):
            if a.id in used or b.id in used or gen.random() > merge:
                continue
            sa, sb = a.shape, b.shape
            assert isinstance(sa, Tube)
            assert isinstance(sb, Tube)
            pieces = [(sa.start, sa.end), (sb.start, sb.end)]
            segs.append((sa.start, sb.end, a.kind, (a.id, b.id), pieces))
            used |= {a.id, b.id}
    for c in comps:
        if c.id in used:
            continue
        if gen.random() < drop:
            dropped.add(c.id)
            continue
        s = c.shape
        assert isinstance(s, Tube)
        if gen.random() < cut and s.length > 1.0:
            u = gen.uniform(0.3, 0.7)
            gap = gen.uniform(0.05, 0.2) / s.length
            m1 = s.start + (u - gap / 2) * (s.end - s.start)
            m2 = s.start + (u + gap / 2) * (s.end - s.start)
            segs.append((s.start, m1, c.kind, (c.id,), [(s.start, m1)]))
            segs.append((m2, s.end, c.kind, (c.id,), [(m2, s.end)]))
        else:
            segs.append((s.start, s.end, c.kind, (c.id,), [(s.start, s.end)]))
    lo, hi = model.components[0].shape.centre, model.components[0].shape.centre
    allpts = np.array([p for c in comps for p in c.shape.axis])  # type: ignore[union-attr]
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    for _ in range(n_false):
        a = gen.uniform(lo, hi)
        d = gen.normal(size=3)
        d = d / np.linalg.norm(d) * gen.uniform(0.08, 0.22)
        segs.append((a, a + d, None, (), [(a, a + d)]))
    tubes: list[TubeFit] = []
    kinds: list[ComponentKind | None] = []
    ids: list[tuple[str, ...]] = []
    clouds: list[np.ndarray] = []
    n0 = 0
    for a, b, kind, tid, pieces in segs:
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        # a tilt of at most 0.5°, and at most 5 mm at the ends (the endpoint noise budget)
        half = np.linalg.norm(b - a) / 2
        d = _tilted(b - a, gen, min(0.5, float(np.degrees(np.arctan(0.005 / half)))))
        mid = (a + b) / 2
        a2 = mid - d / 2 + gen.uniform(-0.007, 0.007, 3)
        b2 = mid + d / 2 + gen.uniform(-0.007, 0.007, 3)
        pts = np.concatenate(
            [_surface(np.asarray(p), np.asarray(q), gen, 150.0) for p, q in pieces]
        )
        pts = tf.apply(pts)
        clouds.append(pts)
        a2, b2 = tf.apply(np.stack([a2, b2]))
        n_slices = max(1, int(np.linalg.norm(b2 - a2) / 0.1))
        tubes.append(
            TubeFit(
                Tube(a2, b2, diameter=0.0483 + gen.uniform(-0.002, 0.002)),
                np.arange(n0, n0 + len(pts), dtype=np.int64),
                float(gen.uniform(0.001, 0.003)),
                n_slices,
                max(1, n_slices - int(gen.integers(0, 2))),
            )
        )
        n0 += len(pts)
        kinds.append(kind)
        ids.append(tid)
    order = gen.permutation(len(tubes))
    return Perturbed(
        tubes=[tubes[i] for i in order],
        kinds=[kinds[i] for i in order],
        truth_ids=[ids[i] for i in order],
        xyz=np.concatenate(clouds),
        truth=model.transformed(tf),
        transform=tf,
        dropped=dropped,
    )


def role_accuracy(p: Perturbed, comps: list[Component]) -> float:
    """Fraction of the true tubes whose every output component has the truth kind."""
    got: dict[int, set[ComponentKind]] = {}
    for c in comps:
        for i in c.attrs["tubes"]:
            got.setdefault(int(i), set()).add(c.kind)
    true = [i for i, k in enumerate(p.kinds) if k is not None]
    ok = sum(1 for i in true if got.get(i) == {p.kinds[i]})
    return ok / len(true)


def member_keys(comps: Any, bay_name: dict[str, str] | None = None) -> Counter[tuple[Any, ...]]:
    """(kind, bay, lift, side, rail) of the per-bay members, bays renamed by ``bay_name``."""
    out: Counter[tuple[Any, ...]] = Counter()
    for c in comps:
        if c.kind in PER_BAY:
            bay = c.bay if bay_name is None or c.bay is None else bay_name.get(c.bay, "?")
            out[c.kind.value, bay, c.lift, c.attrs.get("side"), c.attrs.get("rail")] += 1
    return out


SITES = [
    {"n_bays": 2, "n_lifts": 1, "stair": False},
    {"n_bays": 3, "n_lifts": 2, "stair": True},
    {"n_bays": 5, "n_lifts": 3, "stair": False},
    {"n_bays": 8, "n_lifts": 4, "stair": True},
]
DEFECTS = ["missing_guardrail", "missing_brace", "oversized_bay", "upright_out_of_plumb"]


def site(k: int, defects: tuple[str, ...] = ()) -> ScaffoldModel:
    m = generate_scaffold(**SITES[k % len(SITES)], rng=k)
    for j, name in enumerate(defects):
        m = inject_defect(m, name, rng=100 * k + j)
    return m


CASES = (
    [(k, ()) for k in range(4)]
    + [(k, (DEFECTS[k],)) for k in range(4)]
    + [(3, tuple(DEFECTS)), (1, ("upright_out_of_plumb", "oversized_bay"))]
)


@pytest.mark.parametrize(("k", "defects"), CASES)
def test_role_accuracy_on_perturbed_truth(k: int, defects: tuple[str, ...]) -> None:
    p = perturbed(site(k, defects), rng=k + 7 * len(defects))
    comps = assign_roles(p.tubes, cloud=p.xyz)
    assert role_accuracy(p, comps) >= 0.98


def test_per_bay_members_match_truth_without_yaw() -> None:
    p = perturbed(site(1), rng=3, yaw_deg=0.0)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    want = member_keys(c for c in p.truth.components if c.id not in p.dropped)
    assert member_keys(comps) == want


def test_horizontals_off_the_grid_and_shadow_levels_make_no_lift() -> None:
    # a stair handrail's level (inside the footprint, off every line and column) and tubes fitted
    # to the deck edge 4 and 15 cm above the lift-1 ledgers leave the lifts as built
    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=1)
    p = perturbed(m, rng=2, yaw_deg=0.0, drop=0.0, n_false=0)
    gen = np.random.default_rng(3)
    tubes, clouds, n0 = list(p.tubes), [p.xyz], len(p.xyz)
    x0 = float(m.bays[1].centre[0])
    extra = [([x0, 0.45, 3.3], [x0, 0.9, 3.3]), ([x0 + 0.3, 0.45, 3.4], [x0 + 0.3, 0.9, 3.4])]
    for c in m.components:
        if c.kind is ComponentKind.LEDGER and c.lift == 1 and c.attrs["side"] == "outer":
            s, e = c.shape.axis  # type: ignore[union-attr]
            extra += [(s + [0, -0.08, 0.04], e + [0, -0.08, 0.04])]
            extra += [(s + [0, -0.04, 0.15], e + [0, -0.04, 0.15])]
    for a, b in extra:
        pts = p.transform.apply(_surface(np.asarray(a, float), np.asarray(b, float), gen, 150.0))
        a2, b2 = p.transform.apply(np.array([a, b], dtype=float))
        n = len(pts)
        tubes.append(TubeFit(Tube(a2, b2, diameter=0.05), np.arange(n0, n0 + n), 0.003, 10, 10))
        clouds.append(pts)
        n0 += n
    comps = assign_roles(tubes, cloud=np.concatenate(clouds))
    want = member_keys(c for c in p.truth.components if c.id not in p.dropped)
    assert member_keys(comps) == want
    ledgers = [c for c in comps if c.kind is ComponentKind.LEDGER and c.lift == 1]
    truth = [c for c in p.truth.components if c.kind is ComponentKind.LEDGER and c.lift == 1]
    assert truth
    assert len(ledgers) == len(truth)
    for c in ledgers:  # each on its own line, not on the deck edge beside it
        assert min(np.linalg.norm(t.centre - c.centre) for t in truth) < 0.02


def test_a_person_standing_on_a_deck_is_no_upright() -> None:
    # a 1.7 m vertical fitted to a person on the lift-1 deck, mid-bay, off every upright line
    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=1)
    p = perturbed(m, rng=2, yaw_deg=0.0, drop=0.0, n_false=0)
    gen = np.random.default_rng(4)
    x0 = float(m.bays[1].centre[0]) + 0.3
    a, b = np.array([x0, 0.67, 2.05]), np.array([x0, 0.67, 3.75])
    pts = p.transform.apply(_surface(a, b, gen, 150.0))
    a2, b2 = p.transform.apply(np.array([a, b]))
    n0 = len(p.xyz)
    person = TubeFit(Tube(a2, b2, diameter=0.05), np.arange(n0, n0 + len(pts)), 0.003, 10, 10)
    comps = assign_roles([*p.tubes, person], cloud=np.concatenate([p.xyz, pts]))
    assert len(p.tubes) not in {i for c in comps for i in c.attrs["tubes"]}
    want = member_keys(c for c in p.truth.components if c.id not in p.dropped)
    assert member_keys(comps) == want  # transoms are not split at the person either


def test_a_shallow_piece_of_a_guardrail_is_no_brace() -> None:
    # SLAM: a guardrail seen in pieces gives short fits some degrees off its axis; one 0.5 m
    # long, climbing 8 degrees, on the outer lift-1 top rail's line past the end of the rail's
    # fit, is part of that rail; a real brace piece (0.6 m at 40 degrees) stays a brace
    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=1)
    p = perturbed(m, rng=2, yaw_deg=0.0, drop=0.0, n_false=0)
    gen = np.random.default_rng(5)
    rail = next(
        c
        for c in m.components
        if c.kind is ComponentKind.GUARDRAIL
        and c.lift == 1
        and c.attrs.get("rail") == "top"
        and c.attrs.get("side") == "outer"
    )
    s, e = rail.shape.axis  # type: ignore[union-attr]
    d = (e - s) / np.linalg.norm(e - s)
    slope = np.tan(np.radians(8.0))
    mid = s + 0.4 * (e - s)
    a, b = mid - 0.25 * (d + [0, 0, slope]), mid + 0.25 * (d + [0, 0, slope])
    x0 = float(m.bays[1].centre[0])
    brace = (np.array([x0, 1.03 + 0.05, 2.6]), np.array([x0 + 0.46, 1.03 + 0.05, 2.985]))
    tubes, clouds, n0 = list(p.tubes), [p.xyz], len(p.xyz)
    for q0, q1 in ((a, b), brace):
        pts = p.transform.apply(_surface(q0, q1, gen, 150.0))
        a2, b2 = p.transform.apply(np.array([q0, q1]))
        tubes.append(
            TubeFit(Tube(a2, b2, diameter=0.05), np.arange(n0, n0 + len(pts)), 0.003, 10, 10)
        )
        clouds.append(pts)
        n0 += len(pts)
    comps = assign_roles(tubes, cloud=np.concatenate(clouds))
    used = {i for c in comps for i in c.attrs["tubes"]}
    assert len(p.tubes) not in {
        i for c in comps if c.kind is ComponentKind.BRACE for i in c.attrs["tubes"]
    }
    assert len(p.tubes) + 1 in used  # the steep piece is still a brace
    assert any(
        c.kind is ComponentKind.BRACE and len(p.tubes) + 1 in c.attrs["tubes"] for c in comps
    )


def test_pieces_of_one_upright_are_one_upright() -> None:
    # SLAM: an upright fitted in two pieces, the upper one 1.8 m long and 0.9 degrees off (its
    # axis extended to the ground lands 8 cm off the column), overlapping the lower by 0.2 m
    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=1)
    p = perturbed(m, rng=2, yaw_deg=0.0, drop=0.0, n_false=0)
    up = next(c for c in p.truth.components if c.kind is ComponentKind.UPRIGHT)
    s, e = up.shape.axis  # type: ignore[union-attr]
    k = next(i for i, ids in enumerate(p.truth_ids) if ids == (up.id,))
    cut = s + 0.7 * (e - s)
    lean = np.array([np.sin(np.radians(0.9)), 0.0, 0.0]) * 1.8
    top = (cut - [0, 0, 0.2], cut - [0, 0, 0.2] + (e - cut) + [0, 0, 0.2] + lean)
    idx = p.tubes[k].point_index
    tubes = list(p.tubes)
    tubes[k] = TubeFit(Tube(s, cut, diameter=0.048), idx, 0.003, 10, 10)
    tubes.append(TubeFit(Tube(top[0], top[1], diameter=0.048), idx, 0.003, 10, 10))
    comps = assign_roles(tubes, cloud=p.xyz)
    ups = [c for c in comps if c.kind is ComponentKind.UPRIGHT]
    n_up = sum(c.kind is ComponentKind.UPRIGHT for c in p.truth.components) - len(
        [i for i in p.dropped if i.startswith("U")]
    )
    assert len(ups) == n_up
    mine = next(c for c in ups if k in c.attrs["tubes"])
    assert mine.attrs["tubes"] == sorted([k, len(tubes) - 1])
    assert abs(mine.shape.length - float(np.linalg.norm(e - s))) < 0.05


def _noisy_ledger() -> tuple[list[TubeFit], np.ndarray, int, Component]:
    """Tubes where an outer lift-1 ledger's fit is a strip 4 cm in front of its axis and 3 cm
    low (residual 12 mm), the cloud, that tube's index and the truth ledger."""
    m = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=1)
    p = perturbed(m, rng=2, yaw_deg=0.0, drop=0.0, merge=0.0, n_false=0)
    led = next(
        c
        for c in p.truth.components
        if c.kind is ComponentKind.LEDGER and c.lift == 1 and c.attrs["side"] == "outer"
    )
    k = next(i for i, ids in enumerate(p.truth_ids) if ids == (led.id,))
    s, e = led.shape.axis  # type: ignore[union-attr]
    off = np.array([0.0, 0.04, -0.03])
    tubes = list(p.tubes)
    tubes[k] = TubeFit(Tube(s + off, e + off, diameter=0.048), p.tubes[k].point_index, 0.012, 1, 1)
    return tubes, p.xyz, k, led


def test_a_noisy_ledger_goes_on_its_grid_line() -> None:
    # SLAM: a ledger's fit is a strip 4 cm in front of its axis and 3 cm low (residual 12 mm,
    # the strip's spread): the member is put on the uprights' line, 3 cm from the truth axis
    tubes, xyz, k, led = _noisy_ledger()
    comps = assign_roles(tubes, cloud=xyz)
    mine = next(c for c in comps if k in c.attrs["tubes"])
    assert mine.kind is ComponentKind.LEDGER
    assert np.linalg.norm(mine.shape.centre - led.shape.centre) < 0.035
    assert abs(mine.shape.centre[2] - led.shape.centre[2] + 0.03) < 0.005  # its own height


def test_role_params_are_used() -> None:
    # the defaults are the tuned thresholds: the same components as without params
    tubes, xyz, k, led = _noisy_ledger()
    plain = assign_roles(tubes, cloud=xyz)
    same = assign_roles(tubes, cloud=xyz, params=RoleParams())
    assert len(plain) == len(same) > 0
    for c, d in zip(plain, same, strict=True):
        assert (c.id, c.kind, c.bay, c.lift, c.attrs) == (d.id, d.kind, d.bay, d.lift, d.attrs)
        assert np.array_equal(c.shape.axis, d.shape.axis)  # type: ignore[union-attr]
    # a residual of 12 mm is no longer noisy: the member keeps its fit, 5 cm off the truth axis
    loose = assign_roles(tubes, cloud=xyz, params=RoleParams(noisy_rms=0.02))
    mine = next(c for c in loose if k in c.attrs["tubes"])
    assert mine.kind is ComponentKind.LEDGER
    assert np.linalg.norm(mine.shape.centre - led.shape.centre) > 0.045
    # fewer points make full evidence: every confidence rises or stays
    sure = assign_roles(tubes, cloud=xyz, params=RoleParams(confidence_points=3.0))
    assert [c.id for c in sure] == [c.id for c in plain]
    assert all(c.confidence >= d.confidence for c, d in zip(sure, plain, strict=True))
    assert any(c.confidence > d.confidence for c, d in zip(sure, plain, strict=True))


def test_role_params_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="line_gap"):
        RoleParams(line_gap=0.0)
    with pytest.raises(InvalidInputError, match="part_share"):
        RoleParams(part_share=1.5)
    with pytest.raises(InvalidInputError, match="frame_min_uprights"):
        RoleParams(frame_min_uprights=2.5)
    with pytest.raises(FrozenInstanceError):
        RoleParams().beside = 0.1  # type: ignore[misc]
    with pytest.raises(InvalidInputError, match="RoleParams"):
        assign_roles([], params={"beside": 0.1})  # type: ignore[arg-type]


def test_split_members_end_at_upright_centrelines() -> None:
    p = perturbed(site(2), rng=5, yaw_deg=0.0, merge=1.0, n_false=0, drop=0.0)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    nodes = np.array([c.shape.start[:2] for c in p.truth.of_kind("upright")])
    assert any(c.kind in (ComponentKind.LEDGER, ComponentKind.TRANSOM) for c in comps)
    for c in comps:
        if c.kind in (ComponentKind.LEDGER, ComponentKind.TRANSOM):
            for end in c.shape.axis:  # type: ignore[union-attr]
                assert np.min(np.linalg.norm(nodes - end[:2], axis=1)) < 0.03
    ledgers = [c for c in comps if c.kind is ComponentKind.LEDGER]
    assert len(ledgers) == len(p.truth.of_kind("ledger"))
    assert any(len(c.attrs["tubes"]) == 1 and c.attrs["columns"] for c in ledgers)


def test_a_bridged_gap_is_not_reported_with_the_cloud() -> None:
    p = perturbed(site(2), rng=11, yaw_deg=0.0, bridge=True, drop=0.0, n_false=0)
    gap = next(iter(p.dropped))
    truth = p.truth[gap]
    with_cloud = assign_roles(p.tubes, cloud=p.xyz)
    near = [
        c
        for c in with_cloud
        if c.kind is ComponentKind.LEDGER and np.linalg.norm(c.centre - truth.centre) < 0.1
    ]
    assert near == []
    assert member_keys(with_cloud) == member_keys(
        c for c in p.truth.components if c.id not in p.dropped
    )
    # without the cloud the axis extent is all there is: the bridged member shows up
    without = assign_roles(p.tubes)
    assert any(
        c.kind is ComponentKind.LEDGER and np.linalg.norm(c.centre - truth.centre) < 0.1
        for c in without
    )


def test_an_out_of_plumb_upright_stays_an_upright() -> None:
    m = inject_defect(site(1), "upright_out_of_plumb", rng=2, tilt_deg=6.0)
    uid = m.metadata["defects"][0]["components"][0]
    p = perturbed(m, rng=2, cut=0.0, drop=0.0)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    i = next(i for i, t in enumerate(p.truth_ids) if t == (uid,))
    kinds = {c.kind for c in comps if i in c.attrs["tubes"]}
    assert kinds == {ComponentKind.UPRIGHT}


def test_points_are_shared_and_confidence_is_bounded() -> None:
    p = perturbed(site(2), rng=4)
    for cloud in (p.xyz, None):
        comps = assign_roles(p.tubes, cloud=cloud)
        assert all(0.0 <= c.confidence <= 1.0 for c in comps)
        assert all(c.n_points > 0 for c in comps)
        ids = [c.id for c in comps]
        assert len(set(ids)) == len(ids)
    # a tube split over two bays gives each its points, never more than it had
    merged = [i for i, t in enumerate(p.truth_ids) if len(t) == 2]
    assert merged
    comps = assign_roles(p.tubes, cloud=p.xyz)
    for i in merged:
        parts = [c for c in comps if c.attrs["tubes"] == [i]]
        assert len(parts) == 2
        assert sum(c.n_points for c in parts) <= p.tubes[i].n_points


def test_without_the_cloud_the_roles_are_the_same() -> None:
    p = perturbed(site(3), rng=9)
    assert role_accuracy(p, assign_roles(p.tubes)) >= 0.98


def test_sides_follow_the_outer_line_under_any_yaw() -> None:
    for yaw in (0.0, 90.0, 180.0, 250.0):
        p = perturbed(site(1), rng=1, yaw_deg=yaw, n_false=0)
        comps = assign_roles(p.tubes, cloud=p.xyz)
        got = Counter(c.attrs.get("side") for c in comps if c.kind is ComponentKind.LEDGER)
        want = Counter(
            c.attrs.get("side") for c in p.truth.of_kind("ledger") if c.id not in p.dropped
        )
        assert got == want, yaw


def test_bad_input() -> None:
    with pytest.raises(InvalidInputError, match="TubeFit"):
        assign_roles([Tube([0, 0, 0], [0, 0, 1])])  # type: ignore[list-item]
    t = TubeFit(Tube([0, 0, 0], [0, 0, 2]), np.arange(5, dtype=np.int64), 0.001, 5, 5)
    with pytest.raises(InvalidInputError, match="outside the cloud"):
        assign_roles([t], cloud=np.zeros((3, 3)))
    assert assign_roles([]) == []


# --- end to end on a real simulated scan


@pytest.fixture(scope="module")
def scanned() -> Any:
    # the public names, imported here: a lost export fails this test (it is not skipped)
    from scaffscan.detect import detect_tubes, level_cloud
    from scaffscan.synth import build_site, scan_tls

    model = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=1)
    scene = build_site(model, rng=1)
    cloud = scan_tls(scene, angular_resolution_deg=0.2, rng=1)
    lev = level_cloud(cloud, rng=1)
    scaffold = lev.cloud.select(lev.masks["scaffold"])
    return model, lev, scaffold, detect_tubes(scaffold, rng=1)


@pytest.mark.slow
def test_end_to_end_on_a_tls_scan(scanned: Any) -> None:
    # on this coarse 0.2 degree scan two tubes are fitted to the lower edge of the outer
    # toe-boards where they meet the deck, 4 cm above the ledgers: they are beside the ledgers
    # (more than 3.5 cm off their tube's axis), not among the tubes that show them
    model, lev, scaffold, tubes = scanned
    comps = assign_roles(tubes, ground_z=lev.ground_z, cloud=scaffold)
    owner = scaffold["component"]
    got: dict[int, set[ComponentKind]] = {}
    for c in comps:
        for i in c.attrs["tubes"]:
            got.setdefault(int(i), set()).add(c.kind)
    n_ok = n_all = 0
    for i, t in enumerate(tubes):
        own = owner[t.point_index]
        own = own[own >= 0]
        if len(own) == 0:
            continue
        kind = model.components[int(np.bincount(own).argmax())].kind
        if kind in TUBE_KINDS:  # a tube on a truth tube: its kind
            n_all += 1
            n_ok += got.get(i) == {kind}
        else:  # a stair stringer, a deck edge: no tube role
            assert i not in got, (i, kind)
    assert n_all >= 10
    assert n_ok / n_all >= 0.9


@pytest.mark.parametrize("n_lifts", [1, 2])
def test_a_free_towers_inner_rails_are_rails_not_a_lift(n_lifts: int) -> None:
    # a one-bay tower railed on all four sides: its inner line carries horizontals at the
    # rails' heights and no inner column has a transom; those levels were ledger levels (a
    # lift at 2.5 and one at 3.0 m), they are its rails, a rail height above its deck
    from scaffscan.synth import tower_plan_scaffold

    m = tower_plan_scaffold(front_bays=1, n_lifts=n_lifts)
    tower = ScaffoldModel(tuple(c for c in m.components if c.attrs.get("run") == 2), ())
    p = perturbed(tower, rng=4, yaw_deg=0.0, drop=0.0, n_false=0)
    comps = assign_roles(p.tubes, cloud=p.xyz)
    assert role_accuracy(p, comps) >= 0.98
    # the base frame (lift 0) and the decks, no more
    assert {c.lift for c in comps if c.kind is ComponentKind.LEDGER} == set(range(n_lifts + 1))
    inner_rails = [
        c
        for c in p.truth.components
        if c.kind is ComponentKind.GUARDRAIL and c.attrs["side"] == "inner"
    ]
    assert len(inner_rails) == 2 * n_lifts
