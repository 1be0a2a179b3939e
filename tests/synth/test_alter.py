"""The later inspection's truth: what alter_scaffold says it changed is what changed."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.synth import alter_scaffold, generate_scaffold, jitter_model


def test_changes_are_as_stated() -> None:
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=3)
    alt = alter_scaffold(m, n_removed=2, n_added=2, n_moved=3, n_changed=1, rng=3)
    back = alt.model.transformed(alt.transform.inverse())
    old_ids, new_ids = {c.id for c in m.components}, {c.id for c in back.components}
    assert old_ids - new_ids == set(alt.removed)
    assert new_ids - old_ids == set(alt.added)
    for cid, dist in alt.moved:
        assert np.linalg.norm(back[cid].centre - m[cid].centre) == pytest.approx(dist, abs=1e-9)
        assert 0.06 <= dist <= 0.3
    for cid in alt.changed:
        assert back[cid].shape.diameter == pytest.approx(m[cid].shape.diameter + 0.012)  # type: ignore[union-attr]
    touched = set(alt.removed) | {k for k, _ in alt.moved} | set(alt.changed)
    for c in m.components:
        if c.id not in touched:
            assert np.allclose(back[c.id].centre, c.centre, atol=1e-9)


def test_jitter_is_seeded_and_small() -> None:
    m = generate_scaffold(n_bays=2, n_lifts=1, rng=0)
    a, b = jitter_model(m, sigma=0.003, rng=5), jitter_model(m, sigma=0.003, rng=5)
    shift = [
        np.linalg.norm(x.centre - y.centre) for x, y in zip(a.components, m.components, strict=True)
    ]
    assert [x.centre.tolist() for x in a.components] == [x.centre.tolist() for x in b.components]
    assert 0 < max(shift) < 0.02


def test_too_many_is_refused() -> None:
    m = generate_scaffold(n_bays=1, n_lifts=1, stair=False, rng=0)
    with pytest.raises(InvalidInputError, match="cannot"):
        alter_scaffold(m, n_removed=100, rng=0)
