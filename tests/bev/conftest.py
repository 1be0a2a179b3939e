"""Clouds sampled from the surfaces of simulated sites (no ray casting, so fast): a known
scaffold, its defects and its truth bays, perturbed with seeded noise."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pytest
import trimesh

from scaffscan.model import ScaffoldModel
from scaffscan.synth import build_site, generate_scaffold, inject_defect


@dataclass(frozen=True)
class Sampled:
    xyz: np.ndarray
    truth: ScaffoldModel
    component: np.ndarray
    """Row i: index of the truth component the point lies on, -1 for the background."""


def sample_site(
    *,
    n_bays: int = 2,
    n_lifts: int = 2,
    defects: Sequence[str] = (),
    stair: bool = True,
    drop_stair: bool = False,
    density: float = 500.0,
    noise: float = 0.01,
    margin: float = 2.0,
    sheeted_bays: Sequence[str] = (),
    rng: int = 0,
) -> Sampled:
    """Points on the site's surfaces within ``margin`` of the scaffold, ``density`` a square
    metre, with Gaussian noise of ``noise`` metres; ``drop_stair`` removes the stair flights
    (the access missing) from the truth before the site is built; ``sheeted_bays`` are wrapped
    in sheeting (its panels sampled like any surface)."""
    gen = np.random.default_rng(rng)
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=stair, rng=gen)
    for d in defects:
        model = inject_defect(model, d, rng=gen)
    if drop_stair:
        model = model.with_components(c for c in model if c.kind.value != "stair")
    site = build_site(model, clutter=True, people=True, rng=gen, sheeted_bays=sheeted_bays)
    mesh = trimesh.Trimesh(site.mesh.vertices, site.mesh.faces, process=False)
    corners = np.vstack([b.corners for b in model.bays])
    lo, hi = corners[:, :2].min(0) - margin, corners[:, :2].max(0) + margin
    centre = mesh.triangles_center[:, :2]
    faces = np.flatnonzero(((centre > lo) & (centre < hi)).all(axis=1))
    sub = mesh.submesh([faces], append=True)
    pts, fi = trimesh.sample.sample_surface(sub, int(sub.area * density), seed=rng)
    comp = site.mesh.face_component[faces][fi]
    pts = pts + gen.normal(0.0, noise, pts.shape)
    return Sampled(np.asarray(pts), site.model, np.asarray(comp))


@pytest.fixture(scope="session")
def two_bays_missing_platform() -> Sampled:
    """Two working bays and a stair bay, two lifts, one platform missing."""
    return sample_site(n_bays=2, n_lifts=2, defects=("missing_platform",), rng=4)


@pytest.fixture(scope="session")
def sampler():
    """:func:`sample_site`, for tests that sample their own site."""
    return sample_site
