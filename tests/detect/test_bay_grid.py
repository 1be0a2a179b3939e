"""complete_bays: the bays behind sheeting, placed from what the scan showed around it.

Each test builds a truth scaffold, "scans" it as a front-only scanner would see it behind a tarp
(every tube point within the tarp's span along the façade is hidden; an upright on the tarp's
edge keeps its outer half), fits a tube to each run of points left, perturbed by a seeded rng,
and recovers the truth's bays.
"""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import BayParams, TubeFit, assign_roles, complete_bays, detect_bays
from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Tube
from scaffscan.synth import generate_scaffold

SHEET_Y = 1.18  # just outside the outer uprights (wall gap 0.3 + width 0.73 + 0.15)


def hidden_scan(
    model: ScaffoldModel, x0: float, x1: float, *, rng: int, bridge: bool = False
) -> tuple[list[TubeFit], np.ndarray]:
    """Tube fits and their points for the tube components of ``model`` with every point at
    x0 < x < x1 hidden (a tarp from x0 to x1 seen from the front); 2 mm noise. With
    ``bridge`` the fits of one horizontal line along the façade are one fit over all of them,
    as a tube detector joining collinear pieces across the tarp makes."""
    gen = np.random.default_rng(rng)
    fits: list[TubeFit] = []
    parts: list[np.ndarray] = []
    n = 0
    for c in model.components:
        if not isinstance(c.shape, Tube) or c.kind is ComponentKind.RAKER:
            continue
        t = c.shape
        m = max(int(t.length / 0.01), 20)
        f = np.sort(gen.uniform(0, 1, m))
        ang = gen.uniform(0, 2 * np.pi, m)
        d = t.direction
        p = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        p /= np.linalg.norm(p)
        q = np.cross(d, p)
        r = t.diameter / 2 + gen.normal(0, 0.002, m)
        pts = (
            t.start
            + f[:, None] * (t.end - t.start)
            + (np.cos(ang) * r)[:, None] * p
            + (np.sin(ang) * r)[:, None] * q
        )
        seen = ~((pts[:, 0] > x0) & (pts[:, 0] < x1))
        # runs of seen points along the axis, each one fit
        idx = np.flatnonzero(seen)
        if len(idx) < 20:
            continue
        breaks = np.flatnonzero(np.diff(f[idx]) * t.length > 0.1) + 1
        for run in np.split(idx, breaks):
            if len(run) < 20:
                continue
            a = t.start + f[run[0]] * (t.end - t.start)
            b = t.start + f[run[-1]] * (t.end - t.start)
            a = a + gen.normal(0, 0.002, 3)
            b = b + gen.normal(0, 0.002, 3)
            fits.append(TubeFit(Tube(a, b), np.arange(n, n + len(run)), 0.002, 10, 10))
            parts.append(pts[run])
            n += len(run)
    return (_bridged(fits) if bridge else fits), np.concatenate(parts)


def _bridged(fits: list[TubeFit]) -> list[TubeFit]:
    """Fits along x on one line (y and z within 2 cm) joined into one."""
    lines: dict[tuple[int, int], list[TubeFit]] = {}
    out = []
    for f in fits:
        d = f.tube.direction
        if abs(d[0]) > 0.99:
            key = (round(f.tube.centre[1] / 0.02), round(f.tube.centre[2] / 0.02))
            lines.setdefault(key, []).append(f)
        else:
            out.append(f)
    for group in lines.values():
        xs = [x for f in group for x in (f.tube.start[0], f.tube.end[0])]
        a, b = group[0].tube.start.copy(), group[0].tube.start.copy()
        a[0], b[0] = min(xs), max(xs)
        idx = np.concatenate([f.point_index for f in group])
        out.append(TubeFit(Tube(a, b), idx, 0.002, 10, 10))
    return out


def tarp(x0: float, x1: float, top: float = 5.2) -> Component:
    corners = [[x0, SHEET_Y, 0.0], [x1, SHEET_Y, 0.0], [x1, SHEET_Y, top], [x0, SHEET_Y, top]]
    return Component(
        "SH1", ComponentKind.SHEETING, Board(corners, thickness=0.0), attrs={"face": "outer"}
    )


def spans(model_bays: tuple[object, ...]) -> list[tuple[float, float]]:
    return [
        (float(b.corners[:, 0].min()), float(b.corners[:, 0].max()))  # type: ignore[attr-defined]
        for b in model_bays
    ]


def grid_of(model: ScaffoldModel, x0: float, x1: float, rng: int) -> tuple[object, object]:
    fits, xyz = hidden_scan(model, x0, x1, rng=rng)
    comps = assign_roles(fits, cloud=xyz)
    bays, comps = detect_bays(comps)
    return complete_bays(bays, comps, sheets=[tarp(x0 - 0.05, x1 + 0.05)], cloud=xyz), bays


@pytest.mark.parametrize(("n_bays", "first", "last", "seed"), [(4, 2, 3, 1), (5, 2, 4, 2)])
def test_a_tarp_on_upright_lines_leaves_every_bay_located(
    n_bays: int, first: int, last: int, seed: int
) -> None:
    model = generate_scaffold(n_bays=n_bays, n_lifts=2, rng=seed)
    x0 = float(model.bay(f"B{first}").corners[:, 0].min())
    x1 = float(model.bay(f"B{last}").corners[:, 0].max())
    done, found = grid_of(model, x0, x1, seed)
    assert len(found) < len(model.bays)  # the tarp hid a column: detect_bays lost a bay
    want = spans(model.bays)
    got = spans(done.bays)
    assert len(got) == len(want)
    assert np.abs(np.array(got) - np.array(want)).max() < 0.03
    hidden = {f"B{k}" for k in range(first, last + 1)}
    assert set(done.placed) >= hidden - {f"B{first}", f"B{last}"}
    for bay in done.bays:
        if bay.id in hidden:
            assert "" in bay.uprights
            assert [lf.lift for lf in bay.lifts] == [1, 2]
    assert done.notes
    assert "SH1" in done.notes[0]


def test_no_member_spans_a_hidden_column() -> None:
    model = generate_scaffold(n_bays=4, n_lifts=2, rng=3)
    x0, x1 = 2.07, 6.21  # B2 and B3; the column at 4.14 is hidden top to bottom
    # members glimpsed 0.5 m past either edge (oblique rays), joined across by the detector
    fits, xyz = hidden_scan(model, x0 + 0.5, x1 - 0.5, rng=3, bridge=True)
    comps = assign_roles(fits, cloud=xyz)
    bays, comps = detect_bays(comps)
    longest_true = max(
        c.shape.length for c in model.of_kind("ledger", "guardrail") if isinstance(c.shape, Tube)
    )
    before = max(c.shape.length for c in comps if c.kind in ("ledger", "guardrail"))
    assert before > longest_true + 0.5  # the roles bridged the hidden column
    done = complete_bays(bays, comps, sheets=[tarp(x0 - 0.05, x1 + 0.05)], cloud=xyz)
    after = [c for c in done.components if c.kind in ("ledger", "guardrail")]
    assert max(c.shape.length for c in after) <= longest_true + 0.05
    cut = [c for c in after if c.attrs.get("cut")]
    assert cut
    for c in cut:  # a piece is kept only where points show it: none spans the hidden column
        lo, hi = sorted(float(v) for v in c.shape.axis[:, 0])
        assert not lo < 4.14 - 0.2 < 4.14 + 0.2 < hi


def test_a_hidden_end_is_no_end() -> None:
    model = generate_scaffold(n_bays=4, n_lifts=1, stair=False, rng=5)
    x1 = float(model.bay("B4").corners[:, 0].max())
    x0 = float(model.bay("B3").corners[:, 0].min())  # B3 and B4 hidden, to the end
    done, _ = grid_of(model, x0 + 0.02, x1 + 0.2, 5)
    got = spans(done.bays)
    assert len(got) == 4
    assert abs(got[-1][1] - x1) < 0.05


def test_without_sheeting_the_bays_found_are_the_grid() -> None:
    model = generate_scaffold(n_bays=4, n_lifts=2, rng=3)
    fits, xyz = hidden_scan(model, 2.07, 6.21, rng=3)
    comps = assign_roles(fits, cloud=xyz)
    bays, comps = detect_bays(comps)
    done = complete_bays(bays, comps, cloud=xyz)
    assert done.bays == tuple(bays)
    assert done.components == comps
    assert done.placed == ()
    assert done.notes == ()


def test_a_long_bay_seen_whole_is_not_split() -> None:
    # an oversized bay (a 4.14 m ledger seen all along) under a short sheet elsewhere stays one
    model = generate_scaffold(n_bays=3, n_lifts=1, bay_length=[2.07, 4.14, 2.07], rng=4,
                              standard_sizes=False)  # fmt: skip
    fits, xyz = hidden_scan(model, 7.0, 7.5, rng=4)
    comps = assign_roles(fits, cloud=xyz)
    bays, comps = detect_bays(comps)
    done = complete_bays(bays, comps, sheets=[tarp(7.0, 7.5)], cloud=xyz)
    assert [round(b.length, 1) for b in done.bays][:3] == [2.1, 4.1, 2.1]


def test_params_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="regular_share"):
        BayParams(regular_share=1.5)
    with pytest.raises(InvalidInputError, match="system_lengths"):
        BayParams(system_lengths=("a",))  # type: ignore[arg-type]
    assert BayParams(system_lengths=(2.57, 2.07)).system_lengths == (2.07, 2.57)
