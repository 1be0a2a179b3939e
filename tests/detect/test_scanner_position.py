"""locate_scanner: a terrestrial scan's grid of azimuths and elevations over flat ground and a
wall, from a known head with range noise; the head recovered from the points alone."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import locate_scanner
from scaffscan.detect._scanner_position import ScannerParams, _edge, _score, _scores
from scaffscan.geometry import FitFailure
from scaffscan.pipeline import simulate

GRID = np.array([612_400.0, 5_817_300.0, 54.0])


def _grid_scan(head, *, step_deg, heading_deg, lowest_deg, noise, rng) -> np.ndarray:
    """The returns of a scanner at ``head`` on ground 1.5 m to 1.7 m under it and a wall 9 m
    in front, its azimuths whole steps from its own heading, elevations from ``lowest_deg``
    up to 30 degrees over a 140-degree window; range noise along each ray."""
    step = np.radians(step_deg)
    az0 = np.radians(heading_deg)
    az = az0 + np.arange(np.ceil(np.radians(20) / step), np.floor(np.radians(160) / step)) * step
    el = np.arange(np.ceil(np.radians(lowest_deg) / step), np.floor(np.radians(30) / step)) * step
    a, e = (g.ravel() for g in np.meshgrid(az, el))
    d = np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    t_ground = np.where(d[:, 2] < 0, (GRID[2] - head[2]) / np.minimum(d[:, 2], -1e-9), np.inf)
    wall_y = head[1] + 9.0 * np.sin(az0 + np.pi / 2)
    wall_x = head[0] + 9.0 * np.cos(az0 + np.pi / 2)
    n = np.array([np.cos(az0 + np.pi / 2), np.sin(az0 + np.pi / 2), 0.0])
    denom = d @ n
    t_wall = np.where(denom > 1e-6, ((np.array([wall_x, wall_y, 0]) - head) @ n) / denom, np.inf)
    t = np.minimum(t_ground, t_wall)
    keep = np.isfinite(t) & (t < 40)
    t = t[keep] + rng.normal(0, noise, keep.sum())
    return head + d[keep] * t[:, None]


@pytest.mark.slow  # a scan of millions of points: seconds
@pytest.mark.parametrize(
    ("step_deg", "height", "heading", "lowest", "seed"),
    [(0.1, 1.5, 17.0, -22.0, 1), (0.05, 1.62, 203.5, -45.0, 2), (0.2, 1.71, 311.0, -30.0, 3)],
)
def test_head_recovered_from_the_ground_rows(step_deg, height, heading, lowest, seed):
    rng = np.random.default_rng(seed)
    head = GRID + [rng.uniform(-30, 30), rng.uniform(-30, 30), height]
    pts = _grid_scan(
        head, step_deg=step_deg, heading_deg=heading, lowest_deg=lowest, noise=0.002, rng=rng
    )
    got = locate_scanner(pts)
    assert not isinstance(got, FitFailure), got
    err = got - head
    assert np.hypot(err[0], err[1]) < 0.005, err  # metres
    assert abs(err[2]) < 0.01, err


@pytest.mark.slow  # a scan of millions of points: seconds
def test_a_height_the_rows_cannot_tell_is_refused():
    # a 300-degree field of view over a 1.62 m tripod: the edge 0.94 m out, and the rows out to
    # 3 m beyond it tell heights apart only up to 0.8 sqrt(0.94 * 3.94) = 1.54 m
    rng = np.random.default_rng(2)
    head = GRID + [5.0, -7.0, 1.62]
    pts = _grid_scan(head, step_deg=0.1, heading_deg=203.5, lowest_deg=-60.0, noise=0.002, rng=rng)
    got = locate_scanner(pts)
    assert isinstance(got, FitFailure)
    assert "height" in got.reason


@pytest.mark.slow  # a scan of millions of points: seconds
def test_no_ground_round_the_scanner_is_refused():
    rng = np.random.default_rng(4)
    head = GRID + [3.0, 4.0, 1.5]
    pts = _grid_scan(head, step_deg=0.1, heading_deg=40.0, lowest_deg=-22.0, noise=0.002, rng=rng)
    wall_only = pts[pts[:, 2] > GRID[2] + 0.5]  # the wall alone: no ground edge round it
    got = locate_scanner(wall_only)
    assert isinstance(got, FitFailure)
    assert not got


@pytest.mark.slow  # a scan of millions of points: seconds
def test_simulated_stations_on_the_ground_located():
    scan = simulate(n_bays=3, n_lifts=2, resolution_deg=0.1, rng=5, offset=GRID, yaw_deg=40.0)
    heads = np.array(scan.truth.metadata["stations"])
    tag = np.asarray(scan.cloud["station"])
    on_lift = heads[:, 2] > GRID[2] + 2.5  # the default plan: one station on the top lift
    assert on_lift.sum() == 1
    for i in np.flatnonzero(~on_lift):  # one on a lift is high over its ground: not measured
        head = heads[i]
        got = locate_scanner(scan.cloud.xyz[tag == i])
        assert not isinstance(got, FitFailure), got
        assert np.abs(got - head).max() < 0.01  # metres


def test_the_batched_edge_score_is_the_one_centre_score():
    # ground points on a ring of radius 2.3 m round (1.1, -0.4), a shadow cut out of it, and
    # scattered points beyond; centres round the true one and far off
    rng = np.random.default_rng(7)
    a = rng.uniform(0, 2 * np.pi, 4000)
    r = 2.3 + rng.exponential(1.5, 4000)
    keep = ~((a > 1.0) & (a < 1.6))
    pts = np.column_stack([1.1 + r * np.cos(a), -0.4 + r * np.sin(a)])[keep]
    centres = np.vstack([[1.1, -0.4], rng.uniform(-4, 6, (300, 2)), [[40.0, 40.0]]])
    p = ScannerParams()
    got = _scores(pts, centres, np.radians(p.bin_deg), p)
    want = np.array([_score(_edge(pts, c, np.radians(p.bin_deg))[0], p) for c in centres])
    assert np.isfinite(want).sum() > 100
    np.testing.assert_array_equal(got, want)
    assert int(np.argmin(got)) == 0
