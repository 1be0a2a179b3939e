"""The segmenter contract (fit returns self, learned state ends in ``_``, NotFittedError before
fit), files written and read back, and the shipped segmenter on a scan it never saw."""

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, MissingFieldError, NotFittedError
from scaffscan.segment import (
    ClassicalSegmenter,
    Segmenter,
    SegmentParams,
    load_segmenter,
    save_segmenter,
    segment_scores,
    segmenter_info,
)

TINY = SegmentParams(max_iter=5, max_leaf_nodes=7, max_train_voxels=2000)


def _scene(seed):
    """Ground (0), two poles (1) and a rail between them (2): about 900 points, labelled."""
    g = np.random.default_rng(seed)
    ground = np.column_stack([g.uniform(0, 3, (400, 2)), np.zeros(400)])
    t = g.uniform(0, 2, 150)
    poles = np.concatenate([np.column_stack([0 * t + x, 0 * t + 1.5, t]) for x in (0.5, 2.5)])
    s = g.uniform(0.6, 2.4, 200)
    rail = np.column_stack([s, 0 * s + 1.5, 0 * s + 1.0])
    xyz = np.concatenate([ground, poles, rail]) + g.normal(0, 0.002, (900, 3))
    label = np.r_[np.zeros(400), np.ones(300), np.full(200, 2)].astype(np.uint8)
    return PointCloud(xyz, {"label": label})


@pytest.fixture(scope="module")
def tiny():
    return ClassicalSegmenter(TINY, rng=1).fit([_scene(1), _scene(2)])


def test_predict_before_fit_raises():
    with pytest.raises(NotFittedError, match="not fitted"):
        ClassicalSegmenter(TINY).predict(_scene(0))
    assert issubclass(NotFittedError, ValueError)


def test_fit_returns_self_and_learned_state_ends_in_underscore(tiny):
    seg = ClassicalSegmenter(TINY, rng=1)
    assert seg.fit(_scene(1)) is seg
    assert isinstance(seg, Segmenter)
    learned = {k for k in vars(seg) if k.endswith("_")}
    assert {"classifier_", "feature_names_", "n_train_voxels_"} <= learned
    assert not {k for k in vars(ClassicalSegmenter(TINY)) if k.endswith("_")}


def test_predict_labels_every_point_in_order(tiny):
    scene = _scene(3)
    pred = tiny.predict(scene)
    assert pred.dtype == np.uint8
    assert pred.shape == (len(scene),)
    s = segment_scores(scene["label"], pred)
    assert s.f1[0] > 0.9  # ground
    assert s.f1[1] > 0.8  # poles
    # the same points shuffled get the same classes
    perm = np.random.default_rng(0).permutation(len(scene))
    assert np.array_equal(tiny.predict(scene.select(perm)), pred[perm])


def test_fit_refuses_bad_labels():
    scene = _scene(1)
    with pytest.raises(MissingFieldError, match="label"):
        ClassicalSegmenter(TINY).fit(PointCloud(scene.xyz))
    with pytest.raises(InvalidInputError, match="one per point"):
        ClassicalSegmenter(TINY).fit([scene], [np.zeros(3)])
    with pytest.raises(InvalidInputError, match=r"classes 0\.\.6"):
        ClassicalSegmenter(TINY).fit([scene], [np.full(len(scene), 9)])


def test_a_segmenter_file_round_trips_and_damage_is_refused(tiny, tmp_path):
    path = save_segmenter(tiny, tmp_path / "tiny.segmenter", training={"scenes": 2})
    back = load_segmenter(path)
    scene = _scene(4)
    assert np.array_equal(back.predict(scene), tiny.predict(scene))
    assert segmenter_info(path)["training"] == {"scenes": 2}
    data = path.read_bytes()
    (tmp_path / "bad.segmenter").write_bytes(data[:-10])
    with pytest.raises(InvalidInputError, match="damaged"):
        load_segmenter(tmp_path / "bad.segmenter")
    (tmp_path / "other.segmenter").write_bytes(b"hello\n")
    with pytest.raises(InvalidInputError, match="not a scaffscan segmenter"):
        load_segmenter(tmp_path / "other.segmenter")
    with pytest.raises(NotFittedError):
        save_segmenter(ClassicalSegmenter(TINY), tmp_path / "unfitted.segmenter")
    assert not (tmp_path / "unfitted.segmenter").exists()


def test_the_same_training_gives_the_same_bytes(tmp_path):
    a = save_segmenter(ClassicalSegmenter(TINY, rng=5).fit(_scene(1)), tmp_path / "a")
    b = save_segmenter(ClassicalSegmenter(TINY, rng=5).fit(_scene(1)), tmp_path / "b")
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.slow
def test_the_shipped_segmenter_on_a_scan_it_never_saw():
    """A 2-bay, 1-lift TLS scan (seed 424242, not a training seed): mean F1 over the classes
    present at least 0.85, vertical and horizontal at least 0.9."""
    from scaffscan.pipeline import simulate

    scan = simulate(n_bays=2, n_lifts=1, resolution_deg=0.2, rng=424242)
    pred = load_segmenter().predict(scan.cloud)
    s = segment_scores(scan.cloud["label"], pred)
    assert s.mean_f1 >= 0.85, s.to_dict()
    assert s.f1[1] >= 0.9
    assert s.f1[2] >= 0.9
