"""detect_tubes on simulated cylinders and a simulated terrestrial scan of a scaffold."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import TubeFit, detect_tubes, level_cloud
from scaffscan.geometry import rotation_matrix
from scaffscan.model import ComponentKind, ScaffoldModel, Tube
from scaffscan.pipeline import simulate
from scaffscan.synth import build_site, generate_scaffold, scan_tls


def _half_cylinder(start: np.ndarray, end: np.ndarray, r: float, rng: np.random.Generator):
    """Points on the side of a cylinder facing one direction (a scanner's view), 1 cm apart."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    d = axis / length
    u = np.cross(d, [0, 0, 1] if abs(d[2]) < 0.9 else [1, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(d, u)
    t = np.arange(0, length, 0.01)
    phi = np.linspace(-np.pi / 2, np.pi / 2, 12)
    tt, pp = np.meshgrid(t, phi)
    rr = r + rng.normal(0, 0.001, tt.shape)
    pts = start + tt.ravel()[:, None] * d
    pts = pts + (rr * np.cos(pp)).ravel()[:, None] * u + (rr * np.sin(pp)).ravel()[:, None] * v
    return pts


@pytest.mark.parametrize(
    ("direction", "length"),
    [([0, 0, 1], 2.0), ([1, 0, 0], 1.5), ([1, 0, 1], 1.8), ([0.3, 0.8, 0.2], 1.2)],
)
def test_a_half_cylinder_in_any_orientation(direction: list[float], length: float) -> None:
    rng = np.random.default_rng(3)
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    start = np.array([835000.2, 817000.7, 12.3])
    end = start + length * d
    fits = detect_tubes(PointCloud(_half_cylinder(start, end, 0.024, rng)))
    assert len(fits) == 1
    tube = fits[0].tube
    assert abs(tube.diameter - 0.048) < 0.002
    assert abs(tube.length - length) < 0.03
    mid = (start + end) / 2
    r = mid - tube.start
    assert np.linalg.norm(r - (r @ tube.direction) * tube.direction) < 0.003
    assert abs(abs(tube.direction @ d) - 1) < 1e-4


def test_wrong_diameters_are_not_tubes() -> None:
    rng = np.random.default_rng(4)
    a, b = np.array([0.0, 0, 0]), np.array([0.0, 0, 1.5])
    assert detect_tubes(PointCloud(_half_cylinder(a, b, 0.07, rng))) == []  # a person's leg
    board = np.c_[rng.uniform(0, 2, 4000), rng.uniform(0, 0.15, 4000), np.zeros(4000)]
    assert detect_tubes(PointCloud(board)) == []  # a toe-board


@pytest.fixture(scope="module")
def scene() -> tuple[ScaffoldModel, PointCloud, list[TubeFit], object]:
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)
    site = build_site(model, rng=1)
    cloud = scan_tls(site, angular_resolution_deg=0.18, rng=1)
    lev = level_cloud(cloud)
    sc = lev.cloud.select(lev.masks["scaffold"])
    return site.model, sc, detect_tubes(sc), lev.to_input.inverse()


def _match(model: ScaffoldModel, fits: list[TubeFit], to_local, i: int) -> TubeFit | None:
    """The fit within 5 degrees whose axis passes within 3 cm of the truth midpoint."""
    shape = model.components[i].shape
    assert isinstance(shape, Tube)
    s, e = to_local.apply(shape.axis)
    dt = (e - s) / np.linalg.norm(e - s)
    best = None
    for f in fits:
        if abs(f.tube.direction @ dt) < np.cos(np.radians(5)):
            continue
        mid = (s + e) / 2 - f.tube.start
        off = np.linalg.norm(mid - (mid @ f.tube.direction) * f.tube.direction)
        along = mid @ f.tube.direction
        on_fit = -0.05 <= along <= f.tube.length + 0.05
        if off < 0.03 and on_fit and (best is None or off < best[0]):
            best = (off, f)
    return None if best is None else best[1]


def _axis_offset(model: ScaffoldModel, f: TubeFit, to_local, i: int) -> float:
    """Distance (m) from the truth tube's midpoint to the fit's axis."""
    s, e = to_local.apply(model.components[i].shape.axis)
    mid = (s + e) / 2 - f.tube.start
    return float(np.linalg.norm(mid - (mid @ f.tube.direction) * f.tube.direction))


GROUPS = {
    "upright": (ComponentKind.UPRIGHT,),
    "horizontal": (ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL),
    "brace": (ComponentKind.BRACE, ComponentKind.RAKER),
}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("group", "min_recall"), [("upright", 0.7), ("horizontal", 0.9), ("brace", 1.0)]
)
def test_recall_and_errors_on_tls(scene, group: str, min_recall: float) -> None:
    # measured on this scan (TLS 0.18 deg, 3 bays x 2 lifts, stair): uprights 7/10 (fragmented:
    # the truth midpoint must lie on a fit), horizontals 40/44 (ledgers under the decks
    # included), braces and rakers 4/4
    model, sc, fits, to_local = scene
    comp = sc["component"]
    idx = [i for i, c in enumerate(model.components) if c.kind in GROUPS[group]]
    idx = [i for i in idx if (comp == i).sum() >= 150]
    assert idx
    found = [(i, _match(model, fits, to_local, i)) for i in idx]
    assert sum(f is not None for _, f in found) >= min_recall * len(idx), group
    axis_err, diam_err = [], []
    for i, f in found:
        if f is None:
            continue
        shape = model.components[i].shape
        s, e = to_local.apply(shape.axis)
        mid = (s + e) / 2 - f.tube.start
        axis_err.append(np.linalg.norm(mid - (mid @ f.tube.direction) * f.tube.direction))
        diam_err.append(abs(f.tube.diameter - shape.diameter))
    assert np.mean(axis_err) <= 0.01
    assert np.mean(diam_err) <= 0.003


@pytest.mark.slow
def test_few_tubes_on_the_background(scene) -> None:
    # measured: 5 of 66 fits lie mostly on stair treads or toe-boards (work left, see issue 3)
    model, sc, fits, _ = scene
    comp = sc["component"]
    assert fits
    bad = 0
    for f in fits:
        on = comp[f.point_index]
        if (on >= 0).mean() <= 0.5:
            bad += 1
            continue
        major = model.components[np.bincount(on[on >= 0]).argmax()].kind
        assert major != ComponentKind.PLATFORM
        bad += major in (ComponentKind.TOE_BOARD, ComponentKind.STAIR)
    assert bad <= 6


@pytest.mark.slow
def test_start_is_the_lower_end(scene) -> None:
    _, _, fits, _ = scene
    assert fits
    for f in fits:
        assert f.tube.start[2] <= f.tube.end[2] + 1e-3  # level tubes: the smaller x first
        assert f.n_points == len(f.point_index) > 0
        assert f.rms < 0.01


def test_rotation_helper_is_used_consistently() -> None:
    # sanity: the helper the tests rely on is a proper rotation
    r = rotation_matrix([0, 0, 1], 30)
    assert np.allclose(r @ r.T, np.eye(3))


@pytest.fixture(scope="module")
def slam_scene() -> tuple[ScaffoldModel, PointCloud, list[TubeFit]]:
    from scaffscan.synth import scan_slam

    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=2)
    site = build_site(model, rng=2)
    cloud = scan_slam(site, horizontal_resolution_deg=0.4, rng=2)
    sc = cloud.select(np.asarray(cloud["component"]) >= 0)  # the scaffold's points (truth)
    return site.model, sc, detect_tubes(sc)


@pytest.mark.slow
def test_slam_noisy_tubes_are_found(slam_scene) -> None:
    # SLAM, 15 mm range noise, two passes with 1 cm drift: fixed-radius axis fits
    from scaffscan.geometry import RigidTransform

    model, sc, fits = slam_scene
    comp = sc["component"]
    ident = RigidTransform.identity()
    idx = [
        i
        for i, c in enumerate(model.components)
        if c.kind in GROUPS["upright"] + GROUPS["horizontal"] and (comp == i).sum() >= 150
    ]
    assert idx
    found = sum(_match(model, fits, ident, i) is not None for i in idx)
    assert found >= 0.7 * len(idx)  # measured 14 of 18 (uprights 5/6, horizontals 9/12)
    for f in fits:
        assert abs(f.tube.diameter - 0.0483) < 0.01


@pytest.fixture(scope="module")
def deck_scene() -> tuple[ScaffoldModel, PointCloud, list[TubeFit], object]:
    # 2 bays x 2 lifts, no stair, TLS 0.12 degrees (2 mm noise): the top lift's transoms lie
    # under the deck, flanked by the ends of its planks a few millimetres from the tube
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=2)
    site = build_site(model, rng=2)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=2)
    lev = level_cloud(cloud)
    sc = lev.cloud.select(lev.masks["scaffold"])
    return site.model, sc, detect_tubes(sc), lev.to_input.inverse()


@pytest.mark.slow
def test_transoms_under_a_deck_are_found(deck_scene) -> None:
    # measured: the three top-lift transoms (59, 419 and 52 points) are found with the tight
    # projection gate; without it none of them is (the plank ends pull the fit off)
    model, sc, fits, to_local = deck_scene
    comp = sc["component"]
    top = max(float(c.shape.start[2]) for c in model.components if c.kind is ComponentKind.TRANSOM)
    idx = [
        i
        for i, c in enumerate(model.components)
        if c.kind is ComponentKind.TRANSOM and float(c.shape.start[2]) > top - 0.1
    ]
    idx = [i for i in idx if (comp == i).sum() >= 40]
    assert len(idx) >= 3
    for i in idx:
        f = _match(model, fits, to_local, i)
        assert f is not None, model.components[i].id
        # the plank ends still widen these fits: measured up to 54 mm (truth 48.3 mm)
        assert abs(f.tube.diameter - 0.0483) < 0.007


@pytest.mark.slow
def test_no_tubes_on_the_planks(deck_scene) -> None:
    # the tight projection gate fits the planks' edges too: those must not come out as tubes
    # (measured: none on the planks, one on a toe-board)
    model, sc, fits, _ = deck_scene
    comp = sc["component"]
    assert fits
    toe = 0
    for f in fits:
        on = comp[f.point_index]
        on = on[on >= 0]
        assert len(on)
        major = model.components[np.bincount(on).argmax()].kind
        assert major is not ComponentKind.PLATFORM
        toe += major is ComponentKind.TOE_BOARD
    assert toe <= 1


@pytest.fixture(scope="module")
def site_2x2():
    """2 bays x 2 lifts, no stair (seed 3), on its site (seed 3): the sparse TLS scene's and
    the two SLAM recall scenes' site, built once."""
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=3)
    return build_site(model, rng=3)


@pytest.fixture(scope="module")
def sparse_scene(site_2x2) -> tuple[ScaffoldModel, PointCloud, object]:
    # 2 bays x 2 lifts at 0.15 degrees: some transoms are seen by one or two scan lines
    site = site_2x2
    cloud = scan_tls(site, angular_resolution_deg=0.15, rng=3)
    lev = level_cloud(cloud)
    return site.model, lev.cloud.select(lev.masks["scaffold"]), lev.to_input.inverse()


def _sparse_transoms(model: ScaffoldModel, sc: PointCloud) -> list[int]:
    comp = sc["component"]
    return [
        i
        for i, c in enumerate(model.components)
        if c.kind is ComponentKind.TRANSOM and 20 <= (comp == i).sum() < 120
    ]


@pytest.mark.slow
def test_transoms_seen_by_a_few_scan_lines_are_found(sparse_scene) -> None:
    # measured: seven transoms of 26 to 54 points; T9 (34 points, two or three a 5 cm slice)
    # was missed before the sparse-member search and is found on 19 of them, axis within 2 mm
    model, sc, to_local = sparse_scene
    fits = detect_tubes(sc)
    idx = _sparse_transoms(model, sc)
    assert len(idx) >= 6
    for i in idx:
        f = _match(model, fits, to_local, i)
        assert f is not None, model.components[i].id
        assert _axis_offset(model, f, to_local, i) < 0.005
        s, e = to_local.apply(model.components[i].shape.axis)
        assert abs(f.tube.length - np.linalg.norm(e - s)) < 0.2


@pytest.mark.slow
def test_no_member_where_the_transoms_were_removed(sparse_scene) -> None:
    # the same scan without those transoms' points: the deck's plank ends and the toe-boards
    # beside the nodes must not come out as a member (measured: none)
    model, sc, to_local = sparse_scene
    idx = _sparse_transoms(model, sc)
    fits = detect_tubes(sc.select(~np.isin(sc["component"], idx)))
    assert [model.components[i].id for i in idx if _match(model, fits, to_local, i)] == []


@pytest.fixture(scope="module")
def tall_scene() -> tuple[ScaffoldModel, PointCloud, list[TubeFit], object]:
    # 2 bays x 4 lifts, yaw 75, tilt 3 (bench site tls-tall-tilt3), TLS 0.1 degrees
    scan = simulate(n_bays=2, n_lifts=4, scanner="tls", resolution_deg=0.1, yaw_deg=75.0,
                    tilt_deg=3.0, rng=10)  # fmt: skip
    lev = level_cloud(scan.cloud.without_fields("label"))
    sc = lev.cloud.select(lev.masks["scaffold"])
    return scan.truth, sc, detect_tubes(sc), lev.to_input.inverse()


@pytest.mark.slow
def test_ledgers_under_toe_boards_are_found(tall_scene) -> None:
    # the first lift's three outer ledgers (472 to 641 points) merge into one wide fit that
    # takes in the toe-boards' feet, 28 mm in radius; it hid the good fit of the scan's radius
    # (23.5 mm) of the same points and was then dropped for its radius, and the ledgers were
    # lost (measured)
    truth, sc, fits, to_local = tall_scene
    comp = sc["component"]
    idx = [
        i
        for i, c in enumerate(truth.components)
        if c.kind is ComponentKind.LEDGER and c.lift == 1 and (comp == i).sum() >= 150
    ]
    assert len(idx) >= 3
    missed = [truth.components[i].id for i in idx if _match(truth, fits, to_local, i) is None]
    assert missed == []


@pytest.mark.slow
def test_no_member_on_the_planks_of_a_tall_scan(tall_scene) -> None:
    # where two bays' planks meet over a transom the scan does not see, their end faces and
    # bottoms fit a tube's circle; the heights of those surfaces are left out of the sparse
    # search (measured: none; without that, one fit of 66 plank points at the top lift)
    truth, sc, fits, _ = tall_scene
    comp = sc["component"]
    boards = (ComponentKind.PLATFORM, ComponentKind.TOE_BOARD)
    on_boards = []
    for f in fits:
        on = comp[f.point_index]
        on = on[on >= 0]
        if len(on) and truth.components[np.bincount(on).argmax()].kind in boards:
            on_boards.append(len(on))
    assert on_boards == []


def _lift_scan(model: ScaffoldModel, seed: int) -> tuple[ScaffoldModel, PointCloud, object]:
    """A TLS scan at 0.12 degrees with the default stations (one on the top working lift)."""
    site = build_site(model, rng=seed)
    lev = level_cloud(scan_tls(site, angular_resolution_deg=0.12, rng=seed))
    return site.model, lev.cloud.select(lev.masks["scaffold"]), lev.to_input.inverse()


@pytest.mark.slow
def test_transoms_flush_in_the_deck_seen_from_the_lift_are_found() -> None:
    # 3 bays x 1 lift: the station on the deck sees the transoms under it from above, their
    # crowns between the planks' ends at the deck's top (380 points each, 97 % on the top);
    # measured: T7 was missed before the node-pinned search (its fits were drawn to the plank
    # tops beside), found with it within 2 mm (T6, found by the projection fits before too:
    # 4.8 mm)
    model, sc, to_local = _lift_scan(generate_scaffold(n_bays=3, n_lifts=1, stair=False, rng=4), 4)
    fits = detect_tubes(sc)
    comp = sc["component"]
    idx = [
        i
        for i, c in enumerate(model.components)
        if c.kind is ComponentKind.TRANSOM and c.lift == 1 and (comp == i).sum() >= 300
    ]
    assert len(idx) >= 2
    for i in idx:
        f = _match(model, fits, to_local, i)
        assert f is not None, model.components[i].id
        assert _axis_offset(model, f, to_local, i) < 0.006


@pytest.mark.slow
def test_a_ledger_seen_from_below_at_a_lift_whose_other_members_were_not_found() -> None:
    # an outer ledger of which the scan saw only the bottom (as tls-big-6x3's lift-2 outer
    # ledgers, 250 points each), and none of the level members at its two uprights at that
    # height: its node height is the lift's, found on the other uprights; measured: the
    # middle bay's (86 points left of 514) is found, and is not without the lift heights
    model, sc, to_local = _lift_scan(generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=5), 5)
    comp = sc["component"]
    level = (ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL)
    outer = [
        (i, c)
        for i, c in enumerate(model.components)
        if c.kind is ComponentKind.LEDGER and c.lift == 2 and c.shape.start[1] < 0.5
    ]
    i, ledger = sorted(outer, key=lambda ic: float(ic[1].shape.start[0]))[1]
    ends = np.array([ledger.shape.start[:2], ledger.shape.end[:2]])
    drop = np.zeros(len(sc), dtype=bool)
    for k, c in enumerate(model.components):
        if k == i or c.kind not in level or abs(c.shape.start[2] - ledger.shape.start[2]) > 0.05:
            continue
        pts = np.array([c.shape.start[:2], c.shape.end[:2]])
        if np.min(np.linalg.norm(pts[:, None, :] - ends[None, :, :], axis=2)) < 0.1:
            drop |= comp == k  # every level member meeting the ledger's two uprights there
    s, e = to_local.apply(ledger.shape.axis)
    below = (sc.xyz[:, 2] - (s[2] + e[2]) / 2) < -0.004
    drop |= (comp == i) & ~below  # only the ledger's bottom is left
    assert ((comp == i) & ~drop).sum() >= 60
    fits = detect_tubes(sc.select(~drop))
    assert _match(model, fits, to_local, i) is not None, ledger.id


def _fits_near(fits: list[TubeFit], shape: Tube, to_local) -> list[int]:
    """Points of the fits within 10 degrees whose axis passes within 4 cm of the tube's
    midpoint."""
    s, e = to_local.apply(shape.axis)
    dt = (e - s) / np.linalg.norm(e - s)
    out = []
    for f in fits:
        mid = (s + e) / 2 - f.tube.start
        along = mid @ f.tube.direction
        off = np.linalg.norm(mid - along * f.tube.direction)
        if (abs(f.tube.direction @ dt) > np.cos(np.radians(10)) and off < 0.04
                and -0.05 <= along <= f.tube.length + 0.05):  # fmt: skip
            out.append(len(f.point_index))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(
    ("seed", "n_bays", "n_lifts", "lift"), [(5, 4, 2, 2), (7, 4, 2, 2), (10, 2, 3, 2)]
)
def test_no_transom_where_it_was_removed_under_a_deck(
    seed: int, n_bays: int, n_lifts: int, lift: int
) -> None:
    # the scaffold scanned again without a lift's transoms: the ends of the planks that met
    # over them (one end face, or two facing ones 5 cm apart) fitted a tube's circle (measured
    # before the bend test: seed 5 a projection fit of 300 points, seed 7 a sparse member of
    # 108, seed 10 a projection fit of 59 between two end faces); a tube's points bend, a
    # face runs straight
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=False, rng=seed)
    gone = [c for c in model.components if c.kind is ComponentKind.TRANSOM and c.lift == lift]
    assert gone
    ids = {c.id for c in gone}
    _, sc, to_local = _lift_scan(
        model.with_components(c for c in model.components if c.id not in ids), seed
    )
    fits = detect_tubes(sc)
    found = {c.id: _fits_near(fits, c.shape, to_local) for c in gone}
    assert {k: v for k, v in found.items() if v} == {}


@pytest.mark.slow
def test_slam_uprights_come_out_whole(slam_scene) -> None:
    # one beam pass sees an upright in pieces: collinear noisy pieces are joined, so most
    # uprights are one fit spanning at least half their length within 5 cm of the axis
    model, sc, fits = slam_scene
    comp = sc["component"]
    whole = total = 0
    for i, c in enumerate(model.components):
        if c.kind is not ComponentKind.UPRIGHT or (comp == i).sum() < 150:
            continue
        assert isinstance(c.shape, Tube)
        s, e = c.shape.axis
        length = float(np.linalg.norm(e - s))
        dt = (e - s) / length
        total += 1
        for f in fits:
            if abs(f.tube.direction @ dt) < np.cos(np.radians(10)):
                continue
            w = (s + e) / 2 - f.tube.start
            if np.linalg.norm(w - (w @ f.tube.direction) * f.tube.direction) > 0.05:
                continue
            ta, tb = sorted([(f.tube.start - s) @ dt, (f.tube.end - s) @ dt])
            if (min(tb, length) - max(ta, 0.0)) / length >= 0.5:
                whole += 1
                break
    assert total >= 4
    assert whole >= total - 2  # measured 5 of 6


def _recall(model: ScaffoldModel, sc: PointCloud, fits: list[TubeFit], to_local) -> dict:
    """Truth tubes with at least 20 scan points, and those a fit matches (within 10 degrees,
    midpoints within 5 cm across the truth axis, overlapping half the shorter: the benchmark's
    gates), per kind."""
    from scaffscan.evaluate import match_components
    from scaffscan.model import TUBE_KINDS, Component

    truth = model.transformed(to_local)
    det = ScaffoldModel(tuple(Component(f"f{i}", "ledger", f.tube) for i, f in enumerate(fits)))
    tubes = ScaffoldModel(tuple(c for c in truth if c.kind in TUBE_KINDS))
    found = match_components(det, tubes).by_truth
    comp = np.asarray(sc["component"])
    out: dict[str, list[int]] = {}
    for i, c in enumerate(truth.components):
        if c.kind in TUBE_KINDS and (comp == i).sum() >= 20:
            n = out.setdefault(c.kind.value, [0, 0])
            n[0] += c.id in found
            n[1] += 1
    return out


@pytest.fixture(scope="module")
def dense_slam(site_2x2) -> dict:
    # 2 bays x 2 lifts, SLAM at the scanner's 0.2 degrees (15 mm range noise, two passes): a
    # tube's cross-section is smeared along the ray into a ribbon that is planar, not linear, on
    # the 3 cm sample, so ledgers and guardrails were found only in pieces or not at all
    from scaffscan.synth import scan_slam

    site = site_2x2
    lev = level_cloud(scan_slam(site, horizontal_resolution_deg=0.2, rng=3))
    sc = lev.cloud.select(lev.masks["scaffold"])
    return _recall(site.model, sc, detect_tubes(sc), lev.to_input.inverse())


@pytest.mark.slow
def test_dense_slam_horizontals_are_found(dense_slam) -> None:
    # measured: ledgers 11/12, guardrails 15/16, uprights 6/6, transoms 4/9, braces 2/2 (before
    # the coarse second sample: 7/12, 10/16, 6/6, 2/9, 1/2)
    r = dense_slam
    assert r["upright"][0] == r["upright"][1] == 6
    assert r["ledger"][0] + r["guardrail"][0] >= 24
    assert r["ledger"][1] + r["guardrail"][1] == 28
    assert r["transom"][0] >= 3
    assert r["brace"][0] == 2


@pytest.mark.slow
def test_slam_with_little_noise(site_2x2) -> None:
    # SLAM with 2 mm range noise (the path that is not noisy): members seen as a strip (a line
    # of points or two, no arc for the slices' circles) are taken from strip fits of leftover
    # fragments; measured uprights 6/6, transoms 2/8, ledgers and guardrails 21/28 (before:
    # 5/6, 0/8, 21/28)
    from scaffscan.synth import scan_slam

    site = site_2x2
    cloud = scan_slam(site, horizontal_resolution_deg=0.4, range_noise=0.002, rng=3)
    lev = level_cloud(cloud)
    sc = lev.cloud.select(lev.masks["scaffold"])
    r = _recall(site.model, sc, detect_tubes(sc), lev.to_input.inverse())
    assert r["upright"][0] == 6
    assert r["ledger"][0] + r["guardrail"][0] >= 20
    assert r["transom"][0] >= 1


def _slam_scan(model: ScaffoldModel, seed: int) -> tuple[ScaffoldModel, PointCloud, object]:
    """A SLAM scan at 0.4 degrees (15 mm range noise), levelled, its scaffold points."""
    from scaffscan.synth import scan_slam

    site = build_site(model, rng=seed)
    lev = level_cloud(scan_slam(site, horizontal_resolution_deg=0.4, rng=seed))
    return site.model, lev.cloud.select(lev.masks["scaffold"]), lev.to_input.inverse()


@pytest.mark.slow
def test_slam_transoms_flush_under_a_deck_are_found() -> None:
    # 3 bays x 2 lifts, SLAM from the ground: the top lift's transoms lie in the gap between the
    # planks' ends, seen from below inside the deck's smear (86 to 108 points); measured: none
    # of T9-T12 was found before the noisy flush search, T9, T10 and T11 are with it (T9, the
    # end transom, once the 0.6 m fit of its bottom and the planks' underside beside it, 5.6
    # degrees askew, holds its corridor only in doubt)
    model, sc, to_local = _slam_scan(
        generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=11), 11
    )
    fits = detect_tubes(sc)
    idx = [
        i for i, c in enumerate(model.components) if c.kind is ComponentKind.TRANSOM and c.lift == 2
    ]
    assert len(idx) == 4
    found = [model.components[i].id for i in idx if _match(model, fits, to_local, i)]
    assert len(found) >= 3, found
    for i in idx:
        f = _match(model, fits, to_local, i)
        if f is not None:
            assert _axis_offset(model, f, to_local, i) < 0.03


@pytest.mark.slow
def test_no_slam_transom_where_it_was_removed_under_a_deck() -> None:
    # the same scaffold without the top lift's transoms: the column over the gap between the
    # planks' ends is empty (measured: no fit near any of the four)
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=11)
    gone = [c for c in model.components if c.kind is ComponentKind.TRANSOM and c.lift == 2]
    ids = {c.id for c in gone}
    _, sc, to_local = _slam_scan(
        model.with_components(c for c in model.components if c.id not in ids), 11
    )
    fits = detect_tubes(sc)
    found = {c.id: _fits_near(fits, c.shape, to_local) for c in gone}
    assert {k: v for k, v in found.items() if v} == {}


@pytest.mark.parametrize(("sign", "face"), [(1.0, 1), (-1.0, -1), (0.0, 0)])
def test_a_flush_band_tells_its_bottom_from_its_crown(sign: float, face: int) -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_noisy import _face

    # generate, perturb, recover: 80 points across a 4 cm column over a tube's axis (radius
    # 24 mm), its bottom (rising away from the plane), its crown (falling) or a flat face (a
    # plank's, no curvature), under 8 mm of height noise (the SLAM sites' band)
    rng = np.random.default_rng(5)
    r = 0.024
    side = rng.uniform(-0.85 * r, 0.85 * r, 80)
    dz = sign * (r - np.sqrt(r**2 - side**2)) + rng.normal(0.0, 0.008, 80)
    assert _face(side, dz - np.median(dz), r, params=TubeParams()) == face


def test_a_sensor_place_among_its_strips_is_no_sensor() -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_noisy import _sensor_z

    # rays of level strips lying in one plane (ground clutter) meet among the strips: no height
    # for the flush search's fallback; a place metres from every strip is the sensor's
    c = np.array([[3.4, -3.0], [3.8, -3.0], [2.9, -3.0], [4.2, -3.0], [1.0, 1.0]])
    res = np.array([0.02, 0.03, 0.01, 0.05, 0.1])
    p = TubeParams()
    assert _sensor_z((np.array([3.5, -2.94]), list(range(5)), c, res), params=p) is None
    far = c + np.array([0.0, 5.0])
    assert _sensor_z((np.array([3.5, -2.94]), list(range(5)), far, res), params=p) == pytest.approx(
        -2.94
    )


def _line_fit(a: list[float], b: list[float]):
    """A noisy-path fit (``_Fit``) from ``a`` to ``b`` (metres), holding no points."""
    from scaffscan.detect._tube_base import _Fit

    a_, b_ = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = (b_ - a_) / np.linalg.norm(b_ - a_)
    empty = np.zeros(0, dtype=np.int64)
    return _Fit(a_, d, 0.024, 0.0, float(np.linalg.norm(b_ - a_)), 0.01, 0.0, empty,
                np.zeros(0), 10, 10)  # fmt: skip


def test_a_ledger_fit_stopping_short_of_its_uprights_sets_their_nodes_on_noisy_scans() -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_nodes import _node_heights

    # slam-defects' second lift: every ledger fit stops 0.18 to 0.44 m short of the uprights it
    # meets (the node's coupler and smears), which left that lift no node height at all
    ups = [_line_fit([0.0, 0.0, 0.0], [0.0, 0.0, 6.0]), _line_fit([2.0, 0.0, 0.0], [2.0, 0.0, 6.0])]
    ledger = _line_fit([0.3, 0.0, 3.97], [1.7, 0.0, 3.97])
    p = TubeParams()
    assert _node_heights(ups, [*ups, ledger], 0.024, params=p) == [[], []]
    nodes = _node_heights(ups, [*ups, ledger], 0.024, reach=p.flush_end, params=p)
    assert nodes == [[pytest.approx(3.97)], [pytest.approx(3.97)]]


def test_an_unclear_flush_band_takes_the_face_of_its_lift() -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_noisy import _flush_noisy

    # generate, perturb, recover: a bay 2 m long and 0.73 m deep, its ledgers fitted at 3.97 m,
    # the transoms' bottoms (radius 24 mm, axis 3.975 m) in the gap between the planks' ends:
    # one shows its curvature (1 mm noise), the other is a flat band (no curvature, 8 mm
    # noise, as on slam-defects' T13); no sensor height. The flat one is the bottom: its axis
    # a radius over it is level with the clear one's, a crown's would lie 4.8 cm lower
    rng = np.random.default_rng(3)
    r, z_axis = 0.024, 3.975
    corners = [(0.0, 0.0), (0.0, 0.73), (2.0, 0.0), (2.0, 0.73)]
    ups = [_line_fit([x, y, 0.0], [x, y, 6.0]) for x, y in corners]
    ledgers = [_line_fit([0.0, y, 3.97], [2.0, y, 3.97]) for y in (0.0, 0.73)]
    n = 150
    y = rng.uniform(0.1, 0.63, 2 * n)
    side = rng.uniform(-0.85 * r, 0.85 * r, 2 * n)
    z = np.concatenate([
        z_axis - np.sqrt(r**2 - side[:n] ** 2) + rng.normal(0.0, 0.001, n),
        z_axis - r + rng.normal(0.0, 0.008, n),
    ])  # fmt: skip
    x = side + np.repeat([2.0, 0.0], n)
    members, replaced = _flush_noisy(
        np.column_stack([x, y, z]), [*ups, *ledgers], r, sensor_z=None, params=TubeParams()
    )
    assert replaced == []
    assert len(members) == 2
    for f in members:
        assert f.point[2] == pytest.approx(z_axis, abs=0.01)
        assert abs(f.direction[1]) == pytest.approx(1.0)


def test_tube_params_defaults_and_a_changed_field() -> None:
    from scaffscan.detect import TubeParams

    # generate, recover: the defaults are what detect_tubes uses without params; a fit must
    # fill arc_bins of the twelve 30-degree sectors about its axis, and a half cylinder (a
    # scanner's view) fills six: asking for all twelve leaves no tube
    rng = np.random.default_rng(3)
    start = np.array([2.0, 1.0, 0.5])
    cloud = PointCloud(_half_cylinder(start, start + [0.0, 0.0, 1.5], 0.024, rng))
    default = detect_tubes(cloud)
    assert len(default) == 1
    same = detect_tubes(cloud, params=TubeParams())
    assert np.array_equal(same[0].tube.start, default[0].tube.start)
    assert np.array_equal(same[0].point_index, default[0].point_index)
    assert detect_tubes(cloud, params=TubeParams(arc_bins=12)) == []


@pytest.mark.parametrize(
    "values",
    [{"noisy": -0.001}, {"neighbours": 16.5}, {"max_rounds": 1}, {"sparse_span": (3.2, 0.5)}],
)
def test_tube_params_refuse_bad_values(values: dict[str, object]) -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.errors import InvalidInputError

    with pytest.raises(InvalidInputError):
        TubeParams(**values)
    with pytest.raises(InvalidInputError, match="TubeParams"):
        detect_tubes(PointCloud(np.zeros((30, 3))), params=values)


def test_every_tube_param_is_documented() -> None:
    import ast
    import inspect
    import itertools

    from scaffscan.detect import TubeParams, _tube_params

    body = next(
        n for n in ast.parse(inspect.getsource(_tube_params)).body if isinstance(n, ast.ClassDef)
    ).body
    documented = {
        a.target.id
        for a, doc in itertools.pairwise(body)
        if isinstance(a, ast.AnnAssign)
        and isinstance(a.target, ast.Name)
        and isinstance(doc, ast.Expr)
        and isinstance(doc.value, ast.Constant)
        and isinstance(doc.value.value, str)
    }
    fields = set(TubeParams.__dataclass_fields__)
    assert len(fields) > 100
    assert fields - documented == set()


def _vertical_piece(pts: np.ndarray, idx: np.ndarray, tilt: np.ndarray):
    """A noisy-path fit (``_Fit``) of the points ``pts[idx]`` along the vertical tilted by the
    plan offset ``tilt`` (2,) per metre of height, through their middle."""
    from scaffscan.detect._tube_base import _Fit

    d = np.array([tilt[0], tilt[1], 1.0])
    d /= np.linalg.norm(d)
    c = pts[idx].mean(axis=0)
    t = (pts[idx] - c) @ d
    return _Fit(c, d, 0.02415, float(t.min()), float(t.max()), 0.01, 0.0, idx, t, 10, 10)


@pytest.mark.parametrize(("gap", "one"), [((1.82, 2.22), True), ((1.82, 2.62), False)])
def test_noisy_pieces_of_an_upright_either_side_of_a_deck_are_one(gap, one: bool) -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_noisy import _join_collinear, _rejoined_uprights

    # generate, perturb, recover: an upright (radius 24.15 mm, axis at x = y = 1 from 0 to 5 m)
    # seen from one side under 8 mm of radial noise, no points across a deck's thickness
    # (1.82-2.22 m: slam-basic's outer upright) or across 0.8 m unseen; its two joined pieces'
    # directions 1.2 degrees off the vertical, opposite ways (as measured there), so the upper
    # piece's head lies 11 cm off the lower one's axis and the join keeps them apart. Fitted
    # again as one, the deck's gap closes; the unseen 0.8 m (over the 0.5 m join gap) stays open
    rng = np.random.default_rng(7)
    r, n = 0.02415, 6000
    z = rng.uniform(0.0, 5.0, n)
    z = z[(z < gap[0]) | (z > gap[1])]
    phi = rng.uniform(-np.pi / 2, np.pi / 2, len(z))
    rho = r + rng.normal(0.0, 0.008, len(z))
    pts = np.column_stack([1.0 + rho * np.cos(phi), 1.0 + rho * np.sin(phi), z])
    tilt = np.tan(np.radians(1.2))
    pieces = [
        _vertical_piece(pts, np.flatnonzero(z < gap[0]), np.array([0.0, tilt])),
        _vertical_piece(pts, np.flatnonzero(z > gap[1]), np.array([0.0, -tilt])),
    ]
    p = TubeParams()
    assert len(_join_collinear(pts, pieces, max_offset=0.02, params=p)) == 2
    out = _rejoined_uprights(pts, pieces, r, 0.008, up=np.array([0.0, 0.0, 1.0]), params=p)
    if not one:
        assert len(out) == 2
        assert all(f is g for f, g in zip(out, pieces, strict=True))
        return
    assert len(out) == 1
    f = out[0]
    ends = f.point + np.array([f.t0, f.t1])[:, None] * f.direction
    assert sorted(ends[:, 2]) == [pytest.approx(0.0, abs=0.05), pytest.approx(5.0, abs=0.05)]
    assert np.abs(ends[:, :2] - 1.0).max() < 0.01


@pytest.mark.parametrize(
    ("case", "n_members"), [("askew", 1), ("aligned", 0), ("askew, no transom", 0)]
)
def test_an_askew_fit_holds_a_flush_corridor_only_in_doubt(case: str, n_members: int) -> None:
    from scaffscan.detect import TubeParams
    from scaffscan.detect._tube_base import _Fit
    from scaffscan.detect._tube_noisy import _flush_noisy

    # generate, perturb, recover: an end transom's bottom (radius 24 mm, axis 3.975 m, 1 mm
    # noise) between uprights 0.73 m apart, and the planks' underside beside it (x 3 to 8 cm,
    # flat at 3.951 m, 8 mm noise) fitted as one 0.6 m level tube, 5.6 degrees askew and 3 cm
    # off the transom's axis at the middle (as on a SLAM scan's end transom): the corridor is
    # searched with that fit's points free, and the transom found replaces it. A fit along the
    # corridor holds it (no search); without the transom the column is empty: nothing found,
    # the askew fit kept
    rng = np.random.default_rng(4)
    r, z_axis = 0.024, 3.975
    corners = [(0.0, 0.0), (0.0, 0.73), (2.0, 0.0), (2.0, 0.73)]
    ups = [_line_fit([x, y, 0.0], [x, y, 6.0]) for x, y in corners]
    ledgers = [_line_fit([0.0, y, 3.97], [2.0, y, 3.97]) for y in (0.0, 0.73)]
    n = 150
    side = rng.uniform(-0.85 * r, 0.85 * r, n)
    z = z_axis - np.sqrt(r**2 - side**2) + rng.normal(0.0, 0.001, n)
    bottom = np.column_stack([side, rng.uniform(0.1, 0.63, n), z])
    planks = np.column_stack([rng.uniform(0.03, 0.08, n), rng.uniform(0.1, 0.63, n),
                              3.951 + rng.normal(0.0, 0.008, n)])  # fmt: skip
    pts = np.concatenate([planks, bottom] if case != "askew, no transom" else [planks])
    ang = np.radians(0.0 if case == "aligned" else 5.6)
    d = np.array([np.sin(ang), np.cos(ang), 0.0])
    c = np.array([0.03, 0.365, 3.951])
    idx = np.arange(len(pts))
    held = _Fit(c, d, r, -0.3, 0.3, 0.01, 0.0, idx, (pts - c) @ d, 10, 10)
    members, replaced = _flush_noisy(
        pts, [*ups, *ledgers, held], r, sensor_z=None, params=TubeParams()
    )
    assert len(members) == n_members
    assert len(replaced) == n_members
    for f in members:
        assert replaced[0] is held
        assert f.point[2] == pytest.approx(z_axis, abs=0.01)
        assert abs(f.point[0]) < 0.01
        assert abs(f.direction[1]) == pytest.approx(1.0)


def _scanned_upright(
    centre: np.ndarray, heads: np.ndarray, rng: np.random.Generator, *, step_deg: float = 0.25
) -> PointCloud:
    """A plumb tube (48.3 mm, 0.15 to 3.0 m) scanned from ``heads`` (k, 3) at ``step_deg``:
    where each beam of the grid first meets it, 2 mm range noise, the ``station`` field set."""
    r, pts, sid = 0.02415, [], []
    for k, h in enumerate(heads):
        to = centre - h[:2]
        dist = float(np.linalg.norm(to))
        az0 = np.arctan2(to[1], to[0])
        half = np.arcsin(r / dist)
        step = np.radians(step_deg)
        az = az0 + np.arange(-half, half, step) + rng.uniform(0, step)
        el = np.arange(np.arctan2(0.15 - h[2], dist), np.arctan2(3.0 - h[2], dist), step)
        aa, ee = np.meshgrid(az, el)
        d = np.stack([np.cos(ee) * np.cos(aa), np.cos(ee) * np.sin(aa), np.sin(ee)], -1)
        d = d.reshape(-1, 3)
        dp = d[:, :2] / np.linalg.norm(d[:, :2], axis=1, keepdims=True)
        o = h[:2] - centre  # plan ray h + s dp meets the circle |x - centre| = r
        b = dp @ o
        disc = b**2 - (o @ o - r * r)
        ok = disc > 0
        s = -b[ok] - np.sqrt(disc[ok])  # plan distance to the near side
        rng_ = s / np.cos(ee.ravel()[ok]) + rng.normal(0, 0.002, ok.sum())
        pts.append(h + rng_[:, None] * d[ok])
        sid.append(np.full(ok.sum(), k, dtype=np.int16))
    cloud = PointCloud(np.concatenate(pts))
    return cloud.with_fields(station=np.concatenate(sid))


def test_an_upright_seen_by_a_few_scan_lines_is_found_with_the_stations() -> None:
    # two stations 10 m off at 0.25 degrees: about 55 points on each, a narrow arc, one or two
    # points per 5 cm slice; the slices' circles find nothing there, nor does the fit without
    # the stations (the arc fits a circle on either side); with them the axis is within 3 mm
    rng = np.random.default_rng(1)
    heads = np.array([[-3.1, 10.3, 1.5], [9.8, 10.3, 1.5]])
    centre = np.array([2.07, 0.3])
    cloud = _scanned_upright(centre, heads, rng)
    assert 80 < len(cloud) < 150
    assert detect_tubes(cloud) == []
    fits = detect_tubes(cloud, stations=heads)
    assert len(fits) == 1
    tube = fits[0].tube
    assert tube.tilt_deg < 1.0
    assert tube.length > 2.5
    mid = tube.start + (1.5 - tube.start[2]) / tube.direction[2] * tube.direction
    assert np.linalg.norm(mid[:2] - centre) < 0.003
    # a station field that names no row of the stations: nothing to place it by
    stray = cloud.with_fields(station=np.full(len(cloud), 7, dtype=np.int16))
    assert detect_tubes(stray, stations=heads) == []
