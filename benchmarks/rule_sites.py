"""The safety-rule benchmark suite: simulated sites with injected defects (``bench_rules.py``).

Each :class:`~sites.SiteSpec` is one call of :func:`scaffscan.pipeline.simulate`. The targets
are recall on seven defects, precision, no defect-bearing bay judged ``safe``, no critical
finding on a clean site and ``not_observed`` for a region no scanner saw, so the suite has:

- 13 TLS sites (0.1 to 0.12 degrees): 10 carry two or three defects, each in a different bay,
  so that every one of ``missing_platform``, ``tilted_platform``, ``oversized_bay``,
  ``missing_toe_board``, ``missing_guardrail``, ``upright_out_of_plumb`` and ``missing_brace``
  appears at least three times; 3 are defect-free;
- 4 SLAM sites (0.3 degrees, one at the scanner's default 0.2): 3 carry the seven defects once
  each, 1 is defect-free;
- one TLS and one SLAM site with a sheeted bay (opaque sheeting, seen by no scanner position),
  away from every bay a defect concerns;
- 3 to 5 working bays (plus the stair bay), 1 to 3 lifts, site-grid coordinates with a yaw on
  some, a whole-cloud tilt of 1 to 2 degrees on some.

``simulate`` injects each defect at a random place drawn from the site's seed; the seeds below
were chosen (with :func:`planned_defects`, which replays that draw without scanning) so that a
site's defects lie in different working bays and the sheeted bay is none of theirs.
``quick`` sites (``bench_rules.py --quick``): one defect site and one clean site per scanner,
the SLAM one sheeted.
"""

from __future__ import annotations

from typing import Any

from sites import GRID, SiteSpec

__all__ = ["BY_NAME", "RULE_DEFECTS", "SITES", "defect_bays", "planned_defects"]

RULE_DEFECTS: tuple[str, ...] = (
    "missing_platform",
    "tilted_platform",
    "oversized_bay",
    "missing_toe_board",
    "missing_guardrail",
    "upright_out_of_plumb",
    "missing_brace",
)
"""The injected defects with a recall target (simulator names = finding codes)."""

_T = 0.12
_T10 = 0.1
_S = 0.3

SITES: tuple[SiteSpec, ...] = (
    # ------------------------------------------------------------------ TLS, with defects
    SiteSpec(
        name="r-tls-plat-rail-plumb", scanner="tls", n_bays=4, n_lifts=2, resolution_deg=_T,
        defects=("missing_platform", "missing_guardrail", "upright_out_of_plumb"), seed=101,
        quick=True,
    ),
    SiteSpec(
        name="r-tls-tilt-toe-brace", scanner="tls", n_bays=5, n_lifts=2, resolution_deg=_T,
        yaw_deg=63.0, offset=GRID,
        defects=("tilted_platform", "missing_toe_board", "missing_brace"), seed=201,
    ),
    SiteSpec(
        name="r-tls-long-plat", scanner="tls", n_bays=3, n_lifts=1, resolution_deg=_T10,
        defects=("oversized_bay", "missing_platform"), seed=301,
    ),
    SiteSpec(
        name="r-tls-rail-brace-3l", scanner="tls", n_bays=4, n_lifts=3, resolution_deg=_T,
        yaw_deg=152.0, offset=GRID, defects=("missing_guardrail", "missing_brace"), seed=403,
    ),
    SiteSpec(
        name="r-tls-plumb-tilt-toe", scanner="tls", n_bays=3, n_lifts=2, resolution_deg=_T,
        tilt_deg=2.0, defects=("upright_out_of_plumb", "tilted_platform", "missing_toe_board"),
        seed=507,
    ),
    SiteSpec(
        name="r-tls-long-toe", scanner="tls", n_bays=5, n_lifts=1, resolution_deg=_T10,
        defects=("oversized_bay", "missing_toe_board"), seed=601,
    ),
    SiteSpec(
        name="r-tls-plat-brace-plumb", scanner="tls", n_bays=4, n_lifts=2, resolution_deg=_T,
        yaw_deg=288.0, tilt_deg=1.0, offset=GRID,
        defects=("missing_platform", "missing_brace", "upright_out_of_plumb"), seed=708,
    ),
    SiteSpec(
        name="r-tls-sheeted", scanner="tls", n_bays=3, n_lifts=3, resolution_deg=_T,
        defects=("tilted_platform", "missing_guardrail"), sheeted_bays=("B3",), seed=801,
    ),
    SiteSpec(
        name="r-tls-long-brace", scanner="tls", n_bays=4, n_lifts=2, resolution_deg=_T,
        yaw_deg=35.0, offset=GRID, defects=("oversized_bay", "missing_brace"), seed=901,
    ),
    SiteSpec(
        name="r-tls-plat-rail-plumb-2", scanner="tls", n_bays=4, n_lifts=2, resolution_deg=_T,
        tilt_deg=1.5, defects=("missing_platform", "missing_guardrail", "upright_out_of_plumb"),
        seed=1003,
    ),
    # ------------------------------------------------------------------ TLS, defect-free
    SiteSpec(
        name="r-tls-clean-3x2", scanner="tls", n_bays=3, n_lifts=2, resolution_deg=_T, seed=151,
        quick=True,
    ),
    SiteSpec(
        name="r-tls-clean-grid", scanner="tls", n_bays=4, n_lifts=1, resolution_deg=_T,
        yaw_deg=211.0, offset=GRID, seed=152,
    ),
    SiteSpec(
        name="r-tls-clean-5x3-tilt", scanner="tls", n_bays=5, n_lifts=3, resolution_deg=_T,
        tilt_deg=1.5, seed=153,
    ),
    # ------------------------------------------------------------------ SLAM
    SiteSpec(
        name="r-slam-plat-tilt-long", scanner="slam", n_bays=4, n_lifts=2, resolution_deg=_S,
        defects=("missing_platform", "tilted_platform", "oversized_bay"), seed=1103,
    ),
    SiteSpec(
        name="r-slam-sheeted", scanner="slam", n_bays=3, n_lifts=2, resolution_deg=_S,
        yaw_deg=121.0, tilt_deg=1.0, offset=GRID,
        defects=("missing_toe_board", "missing_guardrail"), sheeted_bays=("B2",), seed=1203,
        quick=True,
    ),
    SiteSpec(
        name="r-slam-plumb-brace", scanner="slam", n_bays=4, n_lifts=2,
        defects=("upright_out_of_plumb", "missing_brace"), seed=1302,
    ),
    SiteSpec(
        name="r-slam-clean", scanner="slam", n_bays=3, n_lifts=2, resolution_deg=_S,
        yaw_deg=47.0, offset=GRID, seed=1351, quick=True,
    ),
)  # fmt: skip
"""The suite; names are unique."""

BY_NAME: dict[str, SiteSpec] = {s.name: s for s in SITES}


def planned_defects(site: SiteSpec) -> list[dict[str, Any]]:
    """The defect records ``simulate`` will inject for ``site`` (no scan: the same rng draws).

    ``simulate`` draws the scaffold, then each defect in turn, from one generator seeded with
    ``site.seed``; replaying those two steps gives the truth's ``metadata["defects"]``.
    """
    import numpy as np

    from scaffscan.synth import generate_scaffold, inject_defect

    gen = np.random.default_rng(site.seed)
    model = generate_scaffold(n_bays=site.n_bays, n_lifts=site.n_lifts, stair=site.stair, rng=gen)
    for name in site.defects:
        model = inject_defect(model, name, rng=gen)
    return [dict(r) | {"_bays": sorted(defect_bays(model, r))} for r in model.metadata["defects"]]


def defect_bays(model: Any, record: dict[str, Any]) -> set[str]:
    """Truth bays a defect record concerns: an upright's every bay, else the record's bay."""
    if record["defect"] == "upright_out_of_plumb":
        uid = record["components"][0]
        return {b.id for b in model.bays if uid in b.uprights}
    return {record["bay"]} if record.get("bay") else set()
