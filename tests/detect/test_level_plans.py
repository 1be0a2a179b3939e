"""Levelling on scaffolds of several runs (an L, a U round a building) and straight controls,
tilted at random: the vertical is the ground's normal, never a wall's, and the wall mask covers
every face the runs stand along while keeping every run."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.detect import level_cloud

CASES = [
    # plan, front bays, side bays, seed; tilted 1-5 degrees where tilt is True
    ("L", 3, 3, 101, False),  # its side run's ledgers outran the uprights: levelled on +y
    ("U", 5, 2, 107, False),  # levelled on +x
    ("U", 4, 2, 1, False),  # the wall taken the wrong way round at a side face
    ("L", 3, 2, 11, True),
    ("U", 3, 2, 12, True),
    ("straight", 3, 0, 13, True),
    ("O", 3, 2, 14, True),  # a building scaffolded all round, sampled on coarse voxels
]


def _scene(plan: str, front: int, side: int, seed: int, tilt: bool):
    rng = np.random.default_rng(seed)
    opts = {}
    if tilt:
        opts = {"tilt_deg": float(rng.uniform(1.0, 5.0)), "yaw_deg": float(rng.uniform(-180, 180))}
    return pipeline.simulate(
        n_bays=front,
        side_bays=max(side, 1),
        n_lifts=1,
        plan=plan,
        resolution_deg=0.25,
        offset=(835000.0, 817000.0, 20.0),
        rng=seed,
        **opts,
    )


@pytest.mark.slow
@pytest.mark.parametrize(("plan", "front", "side", "seed", "tilt"), CASES)
def test_the_vertical_and_the_walls_of_any_plan(plan, front, side, seed, tilt) -> None:
    scan = _scene(plan, front, side, seed, tilt)
    cloud = scan.cloud.without_fields("label", "component")
    lev = level_cloud(cloud, rng=0)
    # the local +z in the simulator's frame: the true vertical
    placed = np.asarray(scan.truth.metadata["placement"]["matrix"])[:3, :3]
    up = placed.T @ lev.to_input.rotation @ np.array([0.0, 0.0, 1.0])
    assert np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0))) < 0.3
    # the ground at z = 0 under the scaffold: its lowest points (the base plates) just above
    # (measured 0.06-0.11 m; levelled on its side, -0.5 to -1.1 m)
    on = np.asarray(scan.cloud["label"][lev.cloud["input_index"]] > 0)
    assert -0.03 < float(np.percentile(lev.cloud.xyz[on, 2], 0.5)) < 0.15
    sc = lev.masks["scaffold"]
    # every run kept (measured 0.9998-1.0000; a U's run behind a side face taken the wrong way
    # round: 0.79-0.82), the walls masked: what the scaffold mask holds besides the scaffold
    # is a few per cent (measured 0.045-0.090; a wall left in: 0.78-0.84)
    assert sc[on].mean() > 0.995
    assert (sc & ~on).sum() < 0.2 * sc.sum()
