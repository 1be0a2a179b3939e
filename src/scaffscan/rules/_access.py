"""Stairs and access: a stair flight's risers uniform (no tread gone), and a stair reaching
every working level.

A tread is *gone* only where its window holds (almost) no point between two well-seen treads;
a tread not made out otherwise, or a level with no stair where the scan did not cover every
bay, is ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

import numpy as np

from scaffscan.model import ComponentKind, Finding, Stair
from scaffscan.rules._base import Rule, Scene, about, finding, register
from scaffscan.rules._evidence import stair_doubt
from scaffscan.rules._limit import Limit

__all__ = ["Access", "StairRise"]


@register
class StairRise(Rule):
    """A tread gone between two well-seen treads makes one riser twice as high: uneven.

    Gone means its window holds (almost) no point while the treads above and below show at
    least ``CheckParams.tread_seen`` each. A tread not confirmed otherwise (a few points off its
    line, the foot or head of a flight hidden by the flight below or a landing) is
    ``not_observed``.
    """

    id = "stair_rise"
    title = "a stair flight's risers are uniform (no tread missing)"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("uneven_stair", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c in scene.of_kind(ComponentKind.STAIR):
            stair = cast(Stair, c.shape)
            gone = sorted(int(i) for i in c.attrs.get("missing_treads", ()))
            if not gone:
                continue
            empty = {int(i) for i in c.attrs.get("empty_treads", ())}
            counts = [int(v) for v in c.attrs.get("tread_points", ())]
            seen = scene.params.tread_seen
            shown = {i + 1 for i, n in enumerate(counts) if n >= seen and i + 1 not in gone}
            uneven = [i for i in gone if i in empty and {i - 1, i + 1} <= shown]
            unclear = [i for i in gone if i not in uneven]
            where = stair.corners.mean(axis=0)
            if uneven and stair.rise > top + scene.length_tolerance:
                yield finding(
                    self,
                    limit,
                    defect="uneven_stair",
                    location=where,
                    **about(c),
                    measured=2 * stair.rise,
                    limit=stair.rise + top,
                    unit="m",
                    message=(
                        f"stair {c.id}: tread{'s' if len(uneven) > 1 else ''} "
                        f"{', '.join(map(str, uneven))} gone between seen treads, so a riser "
                        f"is {2 * stair.rise:.2f} m against {stair.rise:.2f} m; risers must "
                        f"agree within {limit.show(top)}"
                    ),
                )
            if unclear:
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=where,
                    **about(c),
                    message=(
                        f"stair {c.id}: tread{'s' if len(unclear) > 1 else ''} "
                        f"{', '.join(map(str, unclear))} of {stair.n_steps} not made out (hidden, "
                        "partly seen or missing); check the flight in person"
                    ),
                )


@register
class Access(Rule):
    id = "access"
    title = "a stair reaches every working level"
    defects = ("no_access", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        bays = scene.model.bays
        if not bays:
            return
        reached: set[int] = set()
        for c in scene.of_kind(ComponentKind.STAIR):
            if c.lift is not None:
                reached.add(int(c.lift))
        lifts = sorted({lf.lift for b in bays for lf in b.lifts if lf.platform is not None})
        for lift in lifts:
            if lift in reached:
                continue
            at = [b for b in bays if lift in {lf.lift for lf in b.lifts}]
            z = float(np.mean([next(lf.z for lf in b.lifts if lf.lift == lift) for b in at]))
            loc = [*np.mean([b.centre[:2] for b in at], axis=0), z]
            unseen = [b.id for b in at if not scene.observed(b, lift)]
            doubt = stair_doubt(scene, lift=lift)
            if doubt is not None:
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=loc,
                    lift=lift,
                    message=(
                        f"lift {lift}: no stair found to it, but points in bay {doubt['bay']} "
                        f"fall like one ({doubt['n_treads_seen']} of {doubt['n_steps']} treads "
                        "made out); access not checked"
                    ),
                )
                continue
            if unseen:
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=loc,
                    lift=lift,
                    message=(
                        f"lift {lift}: no stair found to it, but the scan did not cover "
                        f"{', '.join(unseen)}, where one may be; access not checked"
                    ),
                )
                continue
            yield finding(
                self,
                limit,
                defect="no_access",
                location=loc,
                lift=lift,
                message=(
                    f"lift {lift}: no stair reaches it (ladders are not detected: check that "
                    "one serves this level)"
                ),
            )
