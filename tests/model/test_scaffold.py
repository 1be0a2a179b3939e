"""ScaffoldModel.scaled: a change of units."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import Tube
from scaffscan.synth import generate_scaffold


def test_scaled_multiplies_every_length_and_keeps_the_rest() -> None:
    m = generate_scaffold(n_bays=2, n_lifts=1, stair=True, rng=3)
    mm = m.scaled(1000.0)
    assert [c.id for c in mm] == [c.id for c in m]
    for a, b in zip(m, mm, strict=True):
        s, t = a.shape, b.shape
        if isinstance(s, Tube):
            np.testing.assert_allclose(t.axis, s.axis * 1000)
            assert t.diameter == pytest.approx(s.diameter * 1000)
        else:
            np.testing.assert_allclose(t.corners, s.corners * 1000)
    stair = mm.of_kind("stair")[0].shape
    assert stair.rise == pytest.approx(m.of_kind("stair")[0].shape.rise * 1000)
    assert stair.n_steps == m.of_kind("stair")[0].shape.n_steps
    assert mm.bays[0].lifts[0].z == pytest.approx(m.bays[0].lifts[0].z * 1000)
    with pytest.raises(InvalidInputError, match="positive"):
        m.scaled(0.0)
