"""Points take the component whose surface they lie on; points away from every component none."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import SemanticClass, semantic_class
from scaffscan.report import LabelParams, label_points, semantic_labels


@pytest.mark.parametrize("seed", [5, 11])
def test_points_get_the_component_they_were_sampled_on(seed, scene_factory):
    s = scene_factory(seed)
    got = label_points(s.report.model, s.cloud.xyz)
    truth = s.truth_component
    # background points (1.5 m from the scaffold) are never given a component
    assert (got[truth < 0] == -1).all()
    # on a component: the same one, except at joints where two surfaces touch (< 3 %)
    on = truth >= 0
    assert (got[on] >= 0).mean() > 0.995
    assert (got[on] == truth[on]).mean() > 0.97


def test_reach_bounds_how_far_a_point_may_be():
    from scaffscan.model import Component, ScaffoldModel, Tube

    m = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    r = 0.0483 / 2
    pts = [[r + 0.02, 0, 1.0], [r + 0.08, 0, 1.0]]
    assert label_points(m, pts).tolist() == [0, -1]
    assert label_points(m, pts, params=LabelParams(reach=0.1)).tolist() == [0, 0]


def test_semantic_labels_follow_the_kind(scene):
    model = scene.report.model
    comp = np.array([-1, *range(len(model))])
    sem = semantic_labels(model, comp)
    assert sem[0] == SemanticClass.BACKGROUND
    assert sem[1:].tolist() == [int(semantic_class(c.kind)) for c in model.components]


def test_bad_params_are_refused():
    with pytest.raises(InvalidInputError):
        LabelParams(reach=0)
