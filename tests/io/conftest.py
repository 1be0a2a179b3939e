"""Shared fixtures for the io tests: a site-grid cloud with every standard field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.cloud import PointCloud

CORPUS = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "io-corpus"


def site_cloud(n: int = 500, *, seed: int = 7) -> PointCloud:
    """Points at site-grid coordinates (x ~ 835000.123, y ~ 817000.456) with standard fields,
    grouped by station 0, 1, 2 as E57 stores them."""
    rng = np.random.default_rng(seed)
    xyz = np.column_stack(
        [
            835000.123 + rng.uniform(0, 12, n),
            817000.456 + rng.uniform(0, 3, n),
            rng.uniform(0, 20, n),
        ]
    )
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return PointCloud(
        xyz,
        {
            "intensity": rng.integers(0, 4096, n),
            "rgb": rng.integers(0, 256, (n, 3)),
            "normal": normal,
            "label": rng.integers(0, 8, n),
            "component": rng.integers(-1, 300, n),
            "station": np.sort(rng.integers(0, 3, n)),
        },
    )


@pytest.fixture
def cloud() -> PointCloud:
    return site_cloud()
