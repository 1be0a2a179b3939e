"""Gravity first: the uprights, decks and ground measured against the input's vertical, and the
choice between sloped ground, a leaning scaffold and an unlevelled cloud."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import LevelParams, level_cloud, point_features
from scaffscan.detect._level_reference import (
    Measured,
    Plane,
    angle_deg,
    choose_vertical,
    measure_verticals,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import rotation_matrix
from scaffscan.synth import build_site, generate_scaffold, placement, scan_tls, set_on_ground

PRM = LevelParams()
Z = np.array([0.0, 0.0, 1.0])


def _tilted(deg: float, azimuth_deg: float) -> np.ndarray:
    a = np.radians(azimuth_deg)
    t = np.radians(deg)
    return np.array([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)])


def _measured(up, decks, ground) -> Measured:
    g = None if ground is None else Plane(ground, 0.0, 0.01, 1000)
    return Measured(up, 12, decks, 500, g, np.zeros((12, 3)))


# ------------------------------------------------------------------------------ the choice
@pytest.mark.parametrize(
    ("up", "ground", "situation", "reference"),
    [
        ((0.1, 30), (0.0, 0), "level", "input"),
        ((0.2, 10), (6.0, 0), "sloped_ground", "input"),  # ground rising 6 degrees
        ((2.5, 90), (0.0, 0), "leaning_structure", "input"),  # the scaffold leans
        ((3.0, 40), (3.1, 42), "unlevelled_cloud", "ground"),  # all tilted alike
        ((4.0, 200), (4.6, 200), "unlevelled_cloud", "structure"),  # ground sloped a little
        ((2.0, 0), (5.0, 180), "leaning_structure", "input"),  # tilted apart: not a tilt
        ((0.9, 0), (0.0, 0), "leaning_structure", "input"),  # past the lean limit, not relevelled
        ((0.9, 0), (6.0, 0), "leaning_structure", "input"),  # as much on sloped ground
        ((0.8, 120), (0.8, 120), "level", "input"),  # all alike within agree_deg: not a lean
        ((0.3, 120), (0.0, 0), "level", "input"),  # within lean_deg
    ],
)
def test_the_situation_and_the_vertical(up, ground, situation, reference) -> None:
    # measured in a frame turned anyhow: the input's vertical is ``R @ z`` there
    rng = np.random.default_rng(5)
    rot = rotation_matrix(rng.normal(size=3), float(rng.uniform(5.0, 20.0)))
    axis = rot @ Z
    u, g = rot @ _tilted(*up), rot @ _tilted(*ground)
    vertical, rec = choose_vertical(_measured(u, u, g), axis, "auto", PRM)
    assert rec.situation == situation
    assert rec.reference == reference
    assert rec.uprights_deg == pytest.approx(up[0], abs=1e-6)
    assert rec.ground_deg == pytest.approx(ground[0], abs=1e-6)
    want = {"input": axis, "structure": u, "ground": g}[reference]
    assert angle_deg(vertical, want) < 1e-6
    assert rec.correction_deg == pytest.approx(angle_deg(want, axis), abs=1e-6)


def test_the_mode_overrides_the_choice() -> None:
    u, g = _tilted(3.0, 40), _tilted(3.05, 40)
    m = _measured(u, u, g)
    v_in, rec_in = choose_vertical(m, Z, "input", PRM)
    assert rec_in.reference == "input"
    assert angle_deg(v_in, Z) < 1e-5
    assert rec_in.situation == "unlevelled_cloud"  # said, though not acted on
    # structure: levelled on the uprights even where the ground slopes under them
    m2 = _measured(_tilted(0.4, 0), _tilted(0.4, 0), _tilted(8.0, 0))
    v_st, rec_st = choose_vertical(m2, Z, "structure", PRM)
    assert rec_st.reference == "structure"
    assert angle_deg(v_st, _tilted(0.4, 0)) < 1e-5


def test_without_ground_only_a_large_disagreement_overrules_the_input() -> None:
    # a 3 degree lean without ground to compare with stays a lean; 7 degrees is a tilted cloud
    _, lean = choose_vertical(_measured(_tilted(3.0, 90), None, None), Z, "auto", PRM)
    assert lean.reference == "input"
    assert lean.situation == "leaning_structure"
    v, tilt = choose_vertical(_measured(_tilted(7.0, 90), None, None), Z, "auto", PRM)
    assert tilt.reference == "structure"
    assert angle_deg(v, _tilted(7.0, 90)) < 1e-5
    _, none = choose_vertical(_measured(None, None, Z), Z, "auto", PRM)
    assert none.situation == "no_structure"
    assert none.reference == "input"


# ------------------------------------------------------------------------------ measuring
def _synthetic_site(rng, *, lean, slope, step=0.0):
    """Ground sloping ``slope`` degrees along x (a step of ``step`` m at x = 0), and 12
    uprights 4 m tall leaning ``lean`` (degrees, azimuth) together, one 3 degrees more."""
    g = []
    for x in np.arange(-8, 8, 0.08):
        for y in np.arange(-2, 6, 0.08):
            z = np.tan(np.radians(slope)) * x + (step if x >= 0 else 0.0)
            g.append([x, y, z])
    ground = np.array(g) + rng.normal(0, 0.003, (len(g), 3))
    d = _tilted(*lean)
    lines = []
    for k, (x, y) in enumerate([(x, y) for x in np.arange(-5, 6.1, 2.07) for y in (0.3, 1.03)]):
        dk = d if k != 4 else _tilted(lean[0] + 3.0, lean[1])
        base = np.array([x, y, np.tan(np.radians(slope)) * x + 0.6 + (step if x >= 0 else 0.0)])
        t = np.arange(0, 4, 0.02)[:, None]
        lines.append(base + t * dk + rng.normal(0, 0.002, (len(t), 3)))
    return np.r_[ground, np.concatenate(lines)]


@pytest.mark.parametrize(
    ("lean", "slope", "step"),
    [
        ((0.0, 0.0), 7.0, 0.0),
        ((2.0, 90.0), 0.0, 0.0),
        ((1.2, 30.0), 4.0, 0.0),
        ((0.0, 0.0), 0.0, 0.4),
    ],
)
def test_uprights_and_ground_are_measured(lean, slope, step) -> None:
    rng = np.random.default_rng(11)
    p = _synthetic_site(rng, lean=lean, slope=slope, step=step)
    f = point_features(p, k=16)
    m = measure_verticals(
        p, f, p, voxel=0.02, base=None, no_ground=False, gen=np.random.default_rng(0), prm=PRM
    )
    assert m.uprights is not None
    assert m.n_runs >= 10
    # the common direction, not pulled by the one upright leaning 3 degrees more
    assert angle_deg(m.uprights, _tilted(*lean)) < 0.05
    assert m.ground is not None
    # stepped: the larger terrace wins, level; sloped: its slope
    assert angle_deg(m.ground.normal, _tilted(slope, 180.0)) < 0.05


# ------------------------------------------------------------------------------ scans
@pytest.fixture(scope="module")
def sloped():
    model = set_on_ground(
        generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=1), slope_along_deg=5.0
    )
    return scan_tls(build_site(model, rng=1), angular_resolution_deg=0.3, rng=1)


@pytest.mark.slow
def test_sloped_ground_under_a_plumb_scaffold_keeps_gravity(sloped) -> None:
    lev = level_cloud(sloped.without_fields("label", "component"), rng=0)
    assert lev.level is not None
    assert lev.level.reference == "input"
    assert lev.level.situation == "sloped_ground"
    assert lev.level.ground_deg == pytest.approx(5.0, abs=0.05)
    assert lev.level.ground_slope_along_deg == pytest.approx(5.0, abs=0.05)
    # the local z is the input's z: the ground was not taken for horizontal
    z_in = lev.to_input.rotation @ Z
    assert angle_deg(z_in, Z) < 1e-5
    # the masks follow the sloped ground: the scaffold kept, the ground far from it removed
    on = np.asarray(sloped["label"][lev.cloud["input_index"]] > 0)
    assert lev.masks["scaffold"][on].mean() >= 0.99
    assert (~lev.masks["scaffold"][~on]).mean() >= 0.99


@pytest.mark.slow
def test_a_tilted_cloud_is_levelled_and_says_so(sloped) -> None:
    flat = scan_tls(
        build_site(generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=1), rng=1),
        angular_resolution_deg=0.3,
        rng=1,
    ).without_fields("label", "component")
    t = placement(tilt_deg=3.5, tilt_azimuth_deg=70)
    lev = level_cloud(flat.transformed(t), rng=0)
    assert lev.level is not None
    assert lev.level.situation == "unlevelled_cloud"
    assert lev.level.reference != "input"
    assert lev.level.correction_deg == pytest.approx(3.5, abs=0.05)
    # the local z is the truth's up, in the delivered cloud's frame
    z_in = lev.to_input.rotation @ Z
    assert angle_deg(z_in, t.rotation @ Z) < 0.05
    # --level input keeps the tilt
    kept = level_cloud(flat.transformed(t), rng=0, reference="input")
    assert kept.level is not None
    assert kept.level.reference == "input"
    assert angle_deg(kept.to_input.rotation @ Z, Z) < 1e-5


def test_a_bad_reference_is_refused() -> None:
    p = np.random.default_rng(0).uniform(0, 1, (50, 3))
    from scaffscan.cloud import PointCloud

    with pytest.raises(InvalidInputError, match="reference must be one of"):
        level_cloud(PointCloud(p), reference="sideways")


@pytest.mark.slow
def test_inspect_on_sloped_ground_reports_no_frame_finding_and_each_jack() -> None:
    from scaffscan import pipeline

    truth = set_on_ground(
        generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=2), slope_along_deg=5.0
    )
    cloud = scan_tls(build_site(truth, rng=2), angular_resolution_deg=0.2, rng=2)
    report = pipeline.inspect(cloud.without_fields("label", "component"))
    frame = [f for f in report.findings if f.defect in ("upright_out_of_plumb", "tilted_platform")]
    assert frame == []
    assert not [f for f in report.findings if f.defect == "scaffold_lean"]
    level = report.extra["frame"]["level"]
    assert level["situation"] == "sloped_ground"
    assert level["ground_slope_deg"]["along"] == pytest.approx(5.0, abs=0.05)
    # each reported jack against the truth's under the nearest base plate (the foot is found
    # on 5 cm slices: measured within 0.03)
    plates = [(c.shape.centre[:2], c.attrs["jack_height"]) for c in truth.of_kind("base_plate")]
    jacks = level["base_jacks"]
    assert len(jacks) >= 4
    for j in jacks:
        tube = report.model[j["upright"]].shape
        low = tube.start if tube.start[2] < tube.end[2] else tube.end
        d = [float(np.linalg.norm(p - low[:2])) for p, _ in plates]
        assert min(d) < 0.1
        assert j["extension"] == pytest.approx(plates[int(np.argmin(d))][1], abs=0.05)
    # the longest jacks, past the pack's 0.4 m, are findings at their uprights
    long = {f.components[0] for f in report.findings if f.defect == "long_base_jack"}
    assert long == {j["upright"] for j in jacks if j["extension"] > 0.41}


@pytest.fixture(scope="module")
def stepped():
    """A plumb scaffold on ground rising 3 degrees along the façade with a 0.3 m step up
    between its uprights: the lower terrace holds more ground points than the upper one."""
    model = generate_scaffold(n_bays=4, n_lifts=2, stair=False, rng=3)
    xs = [float(c.shape.centre[0]) for c in model.of_kind("base_plate")]
    truth = set_on_ground(
        model, slope_along_deg=3.0, step_x=float(np.median(xs)) + 0.3, step_height=0.3
    )
    cloud = scan_tls(build_site(truth, rng=3), angular_resolution_deg=0.2, rng=3)
    return truth, cloud


@pytest.mark.slow
def test_stepped_ground_is_one_ground_under_the_scaffold(stepped) -> None:
    _, cloud = stepped
    lev = level_cloud(cloud.without_fields("label", "component"), rng=0)
    assert lev.level is not None
    # the right way up: both terraces below the scaffold, the input's z kept
    assert angle_deg(lev.to_input.rotation @ Z, Z) < 1e-5
    assert lev.level.situation == "sloped_ground"
    assert lev.level.ground_slope_along_deg == pytest.approx(3.0, abs=0.3)
    on = np.asarray(cloud["label"][lev.cloud["input_index"]] > 0)
    assert lev.masks["scaffold"][on].mean() >= 0.99
    assert (~lev.masks["scaffold"][~on]).mean() >= 0.99


@pytest.mark.slow
def test_inspect_on_stepped_ground_recovers_the_frame_and_each_jack(stepped) -> None:
    from scaffscan import pipeline
    from scaffscan.evaluate import evaluate, points_per_component

    truth, cloud = stepped
    report = pipeline.inspect(cloud.without_fields("label", "component"))
    frame = ("upright_out_of_plumb", "tilted_platform", "scaffold_lean")
    assert not [f for f in report.findings if f.defect in frame]
    assert report.extra["frame"]["level"]["situation"] == "sloped_ground"
    # the frame recovered as on level ground: every bay, its tubes and decks
    ev = evaluate(report.model, truth, truth_points=points_per_component(cloud, truth))
    assert len(report.model.bays) == len(truth.bays)
    assert ev.scores["upright"].f1 == 1.0
    assert ev.scores["tube"].f1 >= 0.95
    assert ev.scores["platform"].f1 >= 0.95
    # each jack, on either terrace, against the truth's under its plate (within 5 cm)
    plates = [(c.shape.centre[:2], c.attrs["jack_height"]) for c in truth.of_kind("base_plate")]
    jacks = report.extra["frame"]["level"]["base_jacks"]
    # (an upright seen too sparsely below its top lift for its stem to show has none claimed)
    assert len(jacks) > len(plates) // 2
    for j in jacks:
        tube = report.model[j["upright"]].shape
        low = tube.start if tube.start[2] < tube.end[2] else tube.end
        d = [float(np.linalg.norm(p - low[:2])) for p, _ in plates]
        assert min(d) < 0.1
        assert j["extension"] == pytest.approx(plates[int(np.argmin(d))][1], abs=0.05)
    # the plates found lie on the ground under their uprights, on either terrace
    # (under the uprights whose tube reaches down to the foot: 4 of the 10 here, none on one
    # ground height)
    bp = report.model.of_kind("base_plate")
    assert len(bp) >= 4
    for c in bp:
        t = min(truth.of_kind("base_plate"), key=lambda t: np.linalg.norm(t.centre - c.centre))
        assert np.linalg.norm(t.centre - c.centre) < 0.03


@pytest.mark.slow
def test_a_noisy_slam_scan_of_a_level_scaffold_has_no_long_jack() -> None:
    # at a handheld scanner's noise the jack's stem and the tube cannot be told apart: no foot
    # is read high up the upright (which would cut every upright at its first lift)
    from scaffscan import pipeline
    from scaffscan.synth import scan_slam

    truth = generate_scaffold(n_bays=3, n_lifts=2, rng=4)
    cloud = scan_slam(build_site(truth, rng=4), rng=4)
    report = pipeline.inspect(cloud.without_fields("label", "component"), rng=0)
    assert not [f for f in report.findings if f.defect == "long_base_jack"]
    for j in report.extra["frame"]["level"]["base_jacks"]:
        assert j["extension"] < 0.4
    low = [min(c.shape.start[2], c.shape.end[2]) for c in report.model.of_kind("upright")]
    ground = report.extra["frame"]["level"].get("ground_z", min(low))
    assert sum(z - ground < 0.5 for z in low) >= len(low) // 2  # feet near the ground


@pytest.mark.slow
def test_inspect_of_a_leaning_scaffold_finds_its_upper_lifts() -> None:
    # a frame leaning 3 degrees away from the wall: its top lift stands 0.3 m off its feet in
    # plan; the members there are found (in the structure's frame) and the lean is measured
    # against gravity, once
    from scaffscan import pipeline
    from scaffscan.evaluate import evaluate, points_per_component
    from scaffscan.synth import lean_scaffold

    model = generate_scaffold(n_bays=3, n_lifts=3, stair=False, rng=7)
    truth = lean_scaffold(model, lean_deg=3.0, azimuth_deg=90.0)
    cloud = scan_tls(build_site(truth, rng=7), angular_resolution_deg=0.2, rng=7)
    report = pipeline.inspect(cloud.without_fields("label", "component"))
    level = report.extra["frame"]["level"]
    assert level["situation"] == "leaning_structure"
    assert level["reference"] == "input"
    leans = [f for f in report.findings if f.defect == "scaffold_lean"]
    assert len(leans) == 1
    assert leans[0].measured == pytest.approx(3.0, abs=0.3)
    assert not [f for f in report.findings if f.defect == "upright_out_of_plumb"]
    ev = evaluate(report.model, truth, truth_points=points_per_component(cloud, truth))
    assert ev.scores["tube"].f1 >= 0.95
    assert ev.scores["platform"].f1 >= 0.95
    # every bay, and the side protection measured from its decks (in the frame's own frame:
    # against gravity the decks' outer edges stand 2 cm under their middles)
    assert len(report.model.bays) == len(truth.bays)
    assert not report.model.of_kind("sheeting")
    protection = ("missing_guardrail", "guardrail_height", "missing_toe_board", "toe_board_height")
    assert not [f for f in report.findings if f.defect in protection]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_foot_is_found_to_the_point_not_the_slice(seed) -> None:
    # a 38 mm jack stem under a 48.3 mm upright, seen from one side (a half arc, 1 mm noise),
    # the foot at heights the 5 cm slice grid does not line up with: read within 1 cm (the
    # slice's middle alone is up to 4.5 cm high)
    from scaffscan.detect._level_jacks import _foot
    from scaffscan.model import Tube

    rng = np.random.default_rng(seed)
    for foot in rng.uniform(0.12, 0.6, 6):
        z = np.arange(0.0, foot + 1.5, 0.006)
        r = np.where(z < foot, 0.019, 0.02415)
        a = rng.uniform(-np.pi / 2, np.pi / 2, len(z))
        rr = r + rng.normal(0, 0.001, len(z))
        q = np.c_[rr * np.cos(a), rr * np.sin(a), z] + [1.0, 2.0, 0.0]
        tube = Tube([1.0, 2.0, foot + 0.01], [1.0, 2.0, foot + 1.5], diameter=0.0483)
        got = _foot(q, tube, 0.0, 2.5)
        assert got is not None
        assert got == pytest.approx(foot, abs=0.01)
