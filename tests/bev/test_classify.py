"""The learned stage: the shipped network classifies simulated lifts within its stated
accuracy, its verdict can make a unit less safe and never safer, and training runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.bev import (
    CROP_SHAPE,
    LIFT_CLASSES,
    N_CHANNELS,
    UnitClassifier,
    UnitStatus,
    classifier_disagreements,
    classify_units,
    default_classifier,
    detect_units,
    judge_units,
    lift_crops,
    render_bev,
    simulated_lift_crops,
)
from scaffscan.errors import InvalidInputError

SHIPPED_ACCURACY = 0.9
"""The shipped network's accuracy on lifts of sites simulated from seeds it was not trained on
(surface samples, every class): stated in docs/bev.md."""


class _Fixed(UnitClassifier):
    """A classifier that gives every lift the same probabilities."""

    def __init__(self, probs, *, missing_p=0.5, confident_p=0.9):  # no network
        self.probs = np.asarray(probs, dtype=np.float64)
        self.missing_p, self.confident_p = missing_p, confident_p

    def predict(self, crops):
        return np.tile(self.probs, (len(crops), 1))


def test_crops_have_the_stated_shape_and_see_the_deck(two_bays_missing_platform):
    s = two_bays_missing_platform
    img = render_bev(s.xyz)
    bay = next(b for b in s.truth.bays if b.stair is None)
    lifts = [(lf.z, 0.0 if i == 0 else bay.lifts[i - 1].z) for i, lf in enumerate(bay.lifts)]
    crops = lift_crops(img, bay.corners[:, :2], lifts)
    assert crops.shape == (len(lifts), N_CHANNELS, *CROP_SHAPE)
    assert crops.dtype == np.float32
    assert crops.min() >= 0.0
    assert crops.max() <= 1.0
    inner = crops[:, 0, 6:-6, 8:-8].mean(axis=(1, 2))  # the deck window inside the bay
    for lf, share in zip(bay.lifts, inner, strict=True):
        assert (share > 0.8) if lf.platform is not None else (share < 0.4)
    assert (crops[:, 6] == 1.0).all()  # all on the raster


@pytest.mark.slow
def test_the_shipped_network_classifies_seeded_lifts_within_its_stated_accuracy():
    x, y, _ = simulated_lift_crops(n_sites=16, rng=20261222, scanned=False, copies=1)
    assert len(set(y.tolist())) >= 3  # decks, stairs or missing, unseen among them
    pred = default_classifier().predict(x).argmax(axis=1)
    assert float((pred == y).mean()) >= SHIPPED_ACCURACY
    missing = LIFT_CLASSES.index("missing")
    deck = LIFT_CLASSES.index("deck")
    # a missing deck is never read as a deck more than once in twenty
    m = y == missing
    assert m.any()
    assert float((pred[m] == deck).mean()) <= 0.05


def _judged(sampled):
    img = render_bev(sampled.xyz)
    return img, judge_units(img, detect_units(img))


def test_the_classifier_never_makes_a_unit_safer(two_bays_missing_platform):
    img, judged = _judged(two_bays_missing_platform)
    geo = {u.id: u.status for u in judged}
    assert UnitStatus.UNSAFE in geo.values()
    for probs in ([1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]):
        out = classify_units(img, judged, classifier=_Fixed(probs))
        for u in out:
            assert u.geometric_status is geo[u.id]
            if geo[u.id] is not UnitStatus.SAFE:
                assert u.status is not UnitStatus.SAFE
            if geo[u.id] is UnitStatus.UNSAFE:
                assert u.status is UnitStatus.UNSAFE


def test_a_safe_unit_the_classifier_finds_a_deck_missing_in_is_not_observed(
    two_bays_missing_platform,
):
    img, judged = _judged(two_bays_missing_platform)
    out = classify_units(img, judged, classifier=_Fixed([0.1, 0.1, 0.7, 0.1]))
    safe = [u for u in out if u.geometric_status is UnitStatus.SAFE]
    assert safe
    assert all(u.status is UnitStatus.NOT_OBSERVED for u in safe)
    assert "check the unit" in safe[0].reason
    listed = {d["unit"] for d in classifier_disagreements(out)}
    assert {u.id for u in safe} <= listed


def test_an_unseen_unit_is_unsafe_only_where_the_classifier_is_confident(
    two_bays_missing_platform,
):
    img, judged = _judged(two_bays_missing_platform)
    # the map shows nothing at an extra level above every unit: each unit is not observed
    top = max(lf.z for u in judged for lf in u.lifts) + 2.0
    levels = [*(lf.z for lf in judged[0].lifts), top]
    safe = [u for u in judged if u.status is UnitStatus.SAFE]
    unseen = judge_units(img, safe, levels=levels)
    assert unseen
    assert all(u.status is UnitStatus.NOT_OBSERVED for u in unseen)
    sure = classify_units(img, unseen, classifier=_Fixed([0.02, 0.02, 0.95, 0.01]))
    assert all(u.status is UnitStatus.UNSAFE for u in sure)
    unsure = classify_units(img, unseen, classifier=_Fixed([0.2, 0.1, 0.6, 0.1]))
    assert all(u.status is UnitStatus.NOT_OBSERVED for u in unsure)
    assert all(u.classifier.status is UnitStatus.UNSAFE for u in unsure)


def test_agreeing_verdicts_are_kept_and_not_listed(two_bays_missing_platform):
    img, judged = _judged(two_bays_missing_platform)
    out = classify_units(img, judged, classifier=_Fixed([0.97, 0.01, 0.01, 0.01]))
    for u, g in zip(out, judged, strict=True):
        assert u.status is g.status
        assert u.classifier.status is UnitStatus.SAFE
    listed = {d["unit"] for d in classifier_disagreements(out)}
    assert listed == {u.id for u in judged if u.status is not UnitStatus.SAFE}
    d = out[0].to_dict()
    assert d["geometric_status"] == judged[0].status.value
    assert set(d["classifier"]["lifts"][0]) == set(LIFT_CLASSES)


def test_unjudged_units_are_refused(two_bays_missing_platform):
    img, judged = _judged(two_bays_missing_platform)
    with pytest.raises(InvalidInputError, match="judge_units"):
        classify_units(img, [replace(judged[0], status=None)], classifier=_Fixed([1, 0, 0, 0]))


def test_a_file_that_is_no_network_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "net.onnx"
    bad.write_bytes(b"not a network")
    with pytest.raises(InvalidInputError, match=r"net\.onnx: not an ONNX network") as e:
        UnitClassifier(bad)
    assert "train-bev" in str(e.value)


def test_crops_of_the_wrong_shape_are_refused():
    with pytest.raises(InvalidInputError, match="crops must have shape"):
        default_classifier().predict(np.zeros((2, N_CHANNELS, 10, 10), np.float32))


@pytest.mark.slow
def test_a_few_training_steps_write_a_network_that_loads(tmp_path):
    pytest.importorskip("torch")  # the train extra
    from scaffscan.bev import train_unit_classifier

    res = train_unit_classifier(
        tmp_path / "net.onnx", seed=3, n_sites=2, epochs=5, max_steps=3, scanned=False
    )
    assert res.steps == 3
    assert res.n_train > 0
    assert sum(res.class_counts.values()) == res.n_train
    clf = UnitClassifier(tmp_path / "net.onnx")
    probs = clf.predict(np.zeros((5, N_CHANNELS, *CROP_SHAPE), np.float32))
    assert probs.shape == (5, len(LIFT_CLASSES))
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-6)
    assert not list(tmp_path.glob(".*.part"))


def test_training_refuses_a_file_that_is_not_onnx(tmp_path):
    pytest.importorskip("torch")
    from scaffscan.bev import train_unit_classifier

    with pytest.raises(InvalidInputError, match=r"\*\.onnx"):
        train_unit_classifier(tmp_path / "net.pt", n_sites=1)
