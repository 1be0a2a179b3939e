"""Shared fixtures for the io tests: a site-grid cloud with every standard field, and the
shared corpus of real files from other projects (``../shared/data/io-corpus`` beside the
checkout, or where ``SCAFFSCAN_IO_CORPUS`` points).

Tests that read the corpus carry ``@needs_corpus``. Without the corpus they are skipped, with
the reason, on a developer's machine, and they fail in CI (``CI`` set, as ``.ci/run`` sets it):
CI must not pass with the corpus tests quietly left out.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from scaffscan.cloud import PointCloud

CORPUS = Path(
    os.environ.get("SCAFFSCAN_IO_CORPUS")
    or Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "io-corpus"
)


def in_ci() -> bool:
    """Whether this run is CI's: ``CI`` set to anything but empty, ``0``, ``false`` or ``no``."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


@pytest.fixture(scope="session")
def corpus() -> Path:
    """The corpus folder; skips the test without it, or fails it in CI."""
    if CORPUS.is_dir():
        return CORPUS
    where = "fetch it there or set SCAFFSCAN_IO_CORPUS"
    if in_ci():
        pytest.fail(f"no corpus at {CORPUS} ({where}): CI must run the corpus tests")
    pytest.skip(f"no corpus at {CORPUS} ({where}); in CI this is a failure")


needs_corpus = pytest.mark.usefixtures("corpus")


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
