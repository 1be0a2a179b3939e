"""Fixtures shared by the report and export tests: an inspected scene with known truth, made
without scanning (cheap): a generated scaffold at site-grid coordinates, a cloud sampled on its
surfaces with seeded noise (each point's true component known) plus background points, and a
report with findings, bay statuses and a compliance section, its texts laced with markup."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.geometry import RigidTransform
from scaffscan.model import Finding, InputInfo, ModelSource, Report, mesh_scaffold
from scaffscan.synth import generate_scaffold

HOSTILE = "<script>alert('x')</script>&<b>"


@dataclass(frozen=True)
class Scene:
    report: Report
    cloud: PointCloud
    truth_component: np.ndarray  # (n,) int: the component each point was sampled on, -1 none
    noise: float


def _sample_surfaces(model, n, rng):
    mesh = mesh_scaffold(model, tube_sections=16)
    tri = mesh.vertices[mesh.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    face = rng.choice(len(area), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return pts, mesh.face_component[face].astype(np.int64)


def make_scene(seed: int = 5, *, n_points: int = 40_000, noise: float = 0.002) -> Scene:
    rng = np.random.default_rng(seed)
    local = generate_scaffold(n_bays=2, n_lifts=1, rng=rng)
    place = RigidTransform.from_yaw_deg(
        float(rng.uniform(0, 90)), translation=(835000.0, 817000.0, 12.0)
    )
    model = local.transformed(place)
    from dataclasses import replace

    model = replace(model, source=ModelSource.AS_BUILT)
    pts, comp = _sample_surfaces(model, n_points, rng)
    pts = pts + rng.normal(scale=noise, size=pts.shape)
    # background: a wall 1.5 m behind the scaffold's far side, away from every component
    lo_l = np.array([-3.0, -2.5, 0.0])
    bg_local = rng.uniform(lo_l, [10.0, -1.5, 4.0], size=(3000, 3))
    bg = place.apply(bg_local)
    xyz = np.vstack([pts, bg])
    truth = np.concatenate([comp, np.full(len(bg), -1)])
    order = rng.permutation(len(xyz))
    xyz, truth = xyz[order], truth[order]
    cloud = PointCloud(xyz, {"intensity": rng.integers(0, 4096, len(xyz))})

    rail = model.of_kind("guardrail")[0]
    b1, b2 = model.bays[0].id, model.bays[1].id
    findings = (
        Finding(
            rule="guardrail.top_rail_height",
            defect="guardrail_height",
            severity="major",
            location=rail.shape.centre,
            message=f"top rail too low {HOSTILE}",
            bay=b1,
            lift=1,
            components=(rail.id,),
            measured=0.82,
            limit=0.95,
            unit="m",
            clause=f"EN 13374 {HOSTILE}",
        ),
        Finding(
            rule="platform_present",
            defect="missing_platform",
            severity="critical",
            location=model.bays[0].corners.mean(axis=0) + [0, 0, 2.0],
            message="no platform at 2.00 m",
            bay=b1,
            lift=1,
            clause="EN 12811-1",
        ),
    )
    missing_at = model.bays[1].corners.mean(axis=0) + [0, 0, 1.0]
    status = {
        "summary": {"safe": 0, "unsafe": 1, "not_observed": len(model.bays) - 1},
        "bays": [
            {
                "bay": b.id,
                "status": "unsafe" if b.id == b1 else "not_observed",
                "findings": [0, 1] if b.id == b1 else [],
                "lifts": [],
            }
            for b in model.bays
        ],
    }
    up = model.of_kind("upright")[0]
    compliance = {
        "design": f"design {HOSTILE}.json",
        "n_inliers": 8,
        "n_design_uprights": 8,
        "rmse": 0.004,
        "summary": [
            {
                "kind": "upright",
                "design": 8,
                "detected": 8,
                "matched": 8,
                "present": 8,
                "deviates": 0,
                "missing": 0,
                "not_observed": 0,
                "extra": 0,
            },
        ],
        "items": [
            {
                "design_id": "U1",
                "kind": "upright",
                "status": "present",
                "as_built": up.id,
                "location": up.shape.centre.tolist(),
                "deviation": {"position": 0.004},
                "bay": None,
                "lift": None,
                "message": "upright U1 present",
            },
            {
                "design_id": "G9",
                "kind": "guardrail",
                "status": "missing",
                "as_built": None,
                "location": missing_at.tolist(),
                "deviation": {},
                "bay": b2,
                "lift": 1,
                "message": f"guardrail G9 missing {HOSTILE}",
            },
        ],
    }
    report = Report(
        model,
        findings=findings,
        input=InputInfo(path=f"scans/site {HOSTILE}.laz", format="laz", n_points=len(xyz)),
        extra={
            "notes": [f"a note {HOSTILE}"],
            "rules": {"id": "en", "name": f"EN {HOSTILE}"},
            "status": status,
            "compliance": compliance,
        },
    )
    return Scene(report, cloud, truth, noise)


@pytest.fixture(scope="session")
def scene() -> Scene:
    """The scene of seed 5 (tests may make others with :func:`make_scene`)."""
    return make_scene(5)


@pytest.fixture(scope="session")
def scene_factory():
    """:func:`make_scene`: ``scene_factory(seed)`` builds the scene of another seed."""
    return make_scene


def boxes_scan(seed: int) -> PointCloud:
    """A scan of somewhere else, no scaffold in it: a ground plane 1.5 m under its scanner and a
    few boxes' faces around it (50,000 points, 2 mm noise)."""
    rng = np.random.default_rng(seed)
    parts = [np.column_stack([rng.uniform(-20, 20, (20000, 2)), np.full(20000, -1.5)])]
    for _ in range(6):
        p = rng.uniform(-0.5, 0.5, (5000, 3))
        p[np.arange(5000), rng.integers(0, 3, 5000)] = rng.choice([-0.5, 0.5], 5000)
        parts.append(rng.uniform(-12, 12, 3) * [1, 1, 0.2] + p * rng.uniform(0.5, 4, 3))
    return PointCloud(np.concatenate(parts) + rng.normal(0, 0.002, (50000, 3)))


@pytest.fixture(scope="session")
def boxes():
    """:func:`boxes_scan`: ``boxes(seed)`` is a scan with no scaffold in it."""
    return boxes_scan
