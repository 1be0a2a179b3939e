"""Scaffolds of more than one run: an L round a building's external corner, a U round both
its corners, a closed plan round all four, and their stations.

The front run is :func:`generate_scaffold`'s (façade along +x, wall at y = 0, inner uprights at
``y = wall_gap``). The building's corner stands at ``x = corner_x``, its side face is the plane
``x = corner_x`` for ``y <= 0``. The side run is a second :func:`generate_scaffold` turned by
-90° about z: its façade runs along -y, its inner uprights at ``x = corner_x + wall_gap``, its
first column on the front run's inner line ``y = wall_gap``, so that its first outer upright is
the front run's last inner upright (the shared corner standard). Metres throughout.

What the side run's first column would double up is left out: its outer upright and base plate
(the shared standard), its transoms (the front run's inner ledger carries them), its end
guardrails and toe-boards (that end opens onto the front run's deck) and its raker.

A U adds a left run the mirror of the side run round the building's other corner at
``x = left_x = wall_gap + bay_width``: a :func:`generate_scaffold` turned by +90° about z (its
façade runs along +y towards the front run), its inner uprights at ``x = bay_width``, its last
column on the front run's inner line, its last outer upright the front run's first inner one.

A closed plan adds a back run, the front run turned by 180° about z, along the building's back
face ``y = back_y``, whose inner line the side runs end on: each side run's last outer upright
is a corner standard of the back run, and what the side run's last column would double up is
left out as at its first.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay, Board, ComponentKind, ScaffoldModel
from scaffscan.synth._scaffold import generate_scaffold
from scaffscan.synth._scanner import RayCaster, clear_spot
from scaffscan.synth._site import Site
from scaffscan.synth._tls import default_stations
from scaffscan.typing import FloatArray

__all__ = [
    "angled_plan_scaffold",
    "angled_plan_stations",
    "l_plan_scaffold",
    "l_plan_stations",
    "o_plan_scaffold",
    "tower_plan_scaffold",
    "tower_plan_stations",
    "u_plan_scaffold",
]

_STATION_DISTANCE = 7.0
"""Front and side stations stand this far beyond the run's outer face, metres."""
_STATION_SPACING = 6.0
_HEAD = 1.5


def l_plan_scaffold(
    *,
    front_bays: int = 3,
    side_bays: int = 2,
    n_lifts: int = 1,
    bay_length: float = 2.07,
    bay_width: float = 0.73,
    wall_gap: float = 0.3,
) -> ScaffoldModel:
    """An L-shaped scaffold round an external corner, as a truth model.

    Parameters
    ----------
    front_bays, side_bays : int
        Working bays of the front run (along +x) and of the side run (along -y), each 1 to 50.
    n_lifts : int
        Working lifts of both runs.
    bay_length, bay_width, wall_gap : float
        As :func:`generate_scaffold`'s, the same for both runs, metres.

    Returns
    -------
    ScaffoldModel
        Source ``truth``; bays ``B1`` .. ``B{front_bays}`` the front run's, then the side run's;
        every component and ``metadata["runs"]`` say which run (``attrs["run"]`` 1 or 2);
        ``metadata["plan"]`` ``{"kind": "L", "corner_x": ..., "front_bays": ...,
        "side_bays": ...}`` is what :func:`~scaffscan.synth.build_site` builds the building from.

    Examples
    --------
    >>> m = l_plan_scaffold(front_bays=2, side_bays=2)
    >>> m.counts()["upright"], len(m.bays)
    (11, 4)
    """
    return _plan_scaffold(front_bays, side_bays, 0, n_lifts, bay_length, bay_width, wall_gap)


def u_plan_scaffold(
    *,
    front_bays: int = 3,
    side_bays: int = 2,
    n_lifts: int = 1,
    bay_length: float = 2.07,
    bay_width: float = 0.73,
    wall_gap: float = 0.3,
) -> ScaffoldModel:
    """A U-shaped scaffold round both external corners of a building's front, as a truth model.

    As :func:`l_plan_scaffold`, with a third run of ``side_bays`` bays along the building's
    left face (``attrs["run"]`` 3, bays after the side run's), sharing the front run's first
    inner upright; ``metadata["plan"]`` has ``"kind": "U"`` and ``"left_x"``.

    Examples
    --------
    >>> m = u_plan_scaffold(front_bays=2, side_bays=2)
    >>> m.counts()["upright"], len(m.bays), sorted(m.metadata["runs"])
    (16, 6, ['1', '2', '3'])
    """
    return _plan_scaffold(
        front_bays, side_bays, side_bays, n_lifts, bay_length, bay_width, wall_gap
    )


def o_plan_scaffold(
    *,
    front_bays: int = 3,
    side_bays: int = 2,
    n_lifts: int = 1,
    bay_length: float = 2.07,
    bay_width: float = 0.73,
    wall_gap: float = 0.3,
) -> ScaffoldModel:
    """A closed scaffold round all four faces of a building, as a truth model.

    As :func:`u_plan_scaffold`, with a fourth run of ``front_bays`` bays along the building's
    back face (``attrs["run"]`` 4, bays after the left run's), sharing the side runs' last outer
    uprights; ``metadata["plan"]`` has ``"kind": "O"`` and ``"back_y"``.

    Examples
    --------
    >>> m = o_plan_scaffold(front_bays=2, side_bays=2)
    >>> m.counts()["upright"], len(m.bays), sorted(m.metadata["runs"])
    (20, 8, ['1', '2', '3', '4'])
    """
    return _plan_scaffold(
        front_bays, side_bays, side_bays, n_lifts, bay_length, bay_width, wall_gap, back=True
    )


def angled_plan_scaffold(
    *,
    front_bays: int = 3,
    side_bays: int = 2,
    angle_deg: float = 45.0,
    n_lifts: int = 1,
    bay_length: float = 2.07,
    bay_width: float = 0.73,
    wall_gap: float = 0.3,
) -> ScaffoldModel:
    """Two runs at ``angle_deg`` to each other round a building's obtuse external corner.

    The front run is :func:`generate_scaffold`'s (façade along +x, no stair, a raker at its
    first column). The building's face turns at the corner by ``angle_deg`` (30 to 60 degrees)
    away from the scaffold: its second face runs from the corner along ``(cos a, -sin a)``. The
    side run stands along that face, ``wall_gap`` from it, its first inner upright the front
    run's last inner one (the shared standard; what its first column would double up there is
    left out: the upright and its base plate), a raker at its last column. Between the two
    runs' outer lines a wedge opens at the corner, closed by each run's end rails and
    toe-boards; no filler deck is laid there. ``attrs["run"]`` 1 and 2, bays ``B1`` ..
    ``B{front_bays}`` the front run's; ``metadata["plan"]`` ``{"kind": "A", "angle_deg": ...,
    "corner": [x, y], "front_bays": ..., "side_bays": ...}`` (the building's corner in plan).

    Examples
    --------
    >>> m = angled_plan_scaffold(front_bays=2, side_bays=2, angle_deg=45.0)
    >>> m.counts()["upright"], len(m.bays), sorted(m.metadata["runs"])
    (11, 4, ['1', '2'])
    """
    if not 30.0 <= float(angle_deg) <= 60.0:
        raise InvalidInputError(f"angle_deg must be 30 to 60 degrees; got {angle_deg!r}")
    if int(side_bays) != side_bays or side_bays < 1:
        raise InvalidInputError(f"side_bays must be an integer >= 1; got {side_bays!r}")
    opts: dict[str, Any] = dict(
        n_lifts=n_lifts, bay_length=bay_length, bay_width=bay_width, wall_gap=wall_gap, stair=False
    )
    front = generate_scaffold(n_bays=front_bays, rakers=[1], **opts)
    counts = _counts(front)
    comps = [replace(c, attrs={**c.attrs, "run": 1}) for c in front.components]
    bays = list(front.bays)
    a = math.radians(float(angle_deg))
    u = np.array([math.cos(a), -math.sin(a)])
    n = np.array([math.sin(a), math.cos(a)])  # out from the second face
    x_end = float(front_bays) * float(bay_length)
    pivot = np.array([x_end, float(wall_gap)])  # the shared standard
    # generate_scaffold's frame: façade along +x, inner line y = wall_gap; turned by -a about
    # z and moved so that its first inner upright stands on the shared standard
    rot = np.array([[u[0], n[0], 0.0], [u[1], n[1], 0.0], [0.0, 0.0, 1.0]])
    start = np.array([0.0, float(wall_gap), 0.0])
    side = generate_scaffold(n_bays=int(side_bays), rakers=[int(side_bays) + 1], **opts)
    side = side.transformed(
        RigidTransform(rotation=rot, translation=np.array([*pivot, 0.0]) - rot @ start)
    )
    shared = {_upright_at(side, column=1, side_="inner"): _upright_at(
        front, column=int(front_bays) + 1, side_="inner"
    )}  # fmt: skip
    dropped = {
        c.id
        for c in side.components
        if c.kind is ComponentKind.BASE_PLATE and c.attrs.get("upright") in shared
    }
    new, new_bays, bay_ids, _ = _renumbered(side, 2, shared, dropped, counts, len(bays))
    # the building's corner: where the two faces (wall_gap behind each inner line) meet
    back = float(wall_gap) * (1.0 - math.cos(a)) / math.sin(a)
    corner = pivot - float(wall_gap) * n + back * u
    plan = {
        "kind": "A",
        "angle_deg": float(angle_deg),
        "corner": [float(corner[0]), float(corner[1])],
        "front_bays": int(front_bays),
        "side_bays": int(side_bays),
    }
    meta = {
        "generator": "scaffscan.synth.angled_plan_scaffold",
        "spec": {"front": front.metadata["spec"], "side": side.metadata["spec"]},
        "plan": plan,
        "runs": {"1": [b.id for b in front.bays], "2": bay_ids},
    }
    return ScaffoldModel((*comps, *new), (*bays, *new_bays), source=front.source, metadata=meta)


def angled_plan_stations(site: Site) -> FloatArray:
    """Scanner positions for :func:`angled_plan_scaffold`'s site, shape (k, 3), metres: 7 m
    beyond each run's outer face (3 m past its ends, one for about every 6 m), and one on the
    top lift of each run, on its middle bay's deck; head 1.5 m above the ground or the deck,
    each moved clear of clutter and people."""
    plan = site.model.metadata.get("plan")
    if not isinstance(plan, dict) or plan.get("kind") != "A":
        raise InvalidInputError("angled_plan_stations needs a site built from angled_plan_scaffold")
    front = site.model.metadata["spec"]["front"]
    wg, bw = float(front["wall_gap"]), float(front["bay_width"])
    length = float(front["bay_length"][0])
    a = math.radians(float(plan["angle_deg"]))
    u = np.array([math.cos(a), -math.sin(a)])
    n = np.array([math.sin(a), math.cos(a)])
    x_end = int(plan["front_bays"]) * length
    heads: list[FloatArray] = []
    out = wg + bw + _STATION_DISTANCE
    for x in np.linspace(-3.0, x_end + 3.0, max(2, math.ceil((x_end + 6) / _STATION_SPACING) + 1)):
        heads.append(np.array([float(x), out, _HEAD]))
    pivot = np.array([x_end, wg])
    run = int(plan["side_bays"]) * length
    for t in np.linspace(3.0, run + 3.0, max(2, math.ceil(run / _STATION_SPACING) + 1)):
        xy = pivot + t * u + (bw + _STATION_DISTANCE) * n
        heads.append(np.array([*xy, _HEAD]))
    decks = [c for c in site.model.of_kind(ComponentKind.PLATFORM) if c.lift is not None]
    top = max((c.lift for c in decks if c.lift is not None), default=None)
    for r in (1, 2):
        mine = [c for c in decks if c.lift == top and c.attrs.get("run") == r]
        if mine:
            board = mine[len(mine) // 2].shape
            assert isinstance(board, Board)
            centre = np.asarray(board.corners, dtype=float).mean(axis=0)
            heads.append(centre + np.array([0.0, 0.0, _HEAD]))
    caster = RayCaster(site)
    return np.array([clear_spot(caster, h) for h in heads])


TOWER_GAP = 1.5
"""A free tower stands this far past the run's last column along the façade, metres."""
TOWER_SET_OUT = 1.0
"""...and this much farther from the wall than the run's inner line, metres."""


def tower_plan_scaffold(
    *,
    front_bays: int = 3,
    n_lifts: int = 1,
    bay_length: float = 2.07,
    bay_width: float = 0.73,
    wall_gap: float = 0.3,
) -> ScaffoldModel:
    """A straight run along the façade and a free-standing tower beside it, as a truth model.

    The run is :func:`generate_scaffold`'s without a stair (``attrs["run"]`` 1). The tower is
    one bay ``bay_length`` by ``bay_width`` and ``n_lifts`` lifts, no member joining it to the
    run, standing :data:`TOWER_GAP` past the run's last column and :data:`TOWER_SET_OUT`
    farther from the wall (its inner uprights at ``y = wall_gap + TOWER_SET_OUT``): nothing
    protects its inner side, so it has top and mid rails and a toe-board there too, as on its
    outer side (``attrs["side"]`` ``"inner"``); no raker (``attrs["run"]`` 2, bay
    ``B{front_bays + 1}``). ``metadata["plan"]`` is ``{"kind": "T", "front_bays": ...,
    "tower_x": ..., "tower_y": ...}`` (the tower's inner-start corner in plan).

    Examples
    --------
    >>> m = tower_plan_scaffold(front_bays=2)
    >>> m.counts()["upright"], len(m.bays), sorted(m.metadata["runs"])
    (10, 3, ['1', '2'])
    """
    opts: dict[str, Any] = dict(
        n_lifts=n_lifts, bay_length=bay_length, bay_width=bay_width, wall_gap=wall_gap, stair=False
    )
    front = generate_scaffold(n_bays=front_bays, **opts)
    counts = _counts(front)
    comps = [replace(c, attrs={**c.attrs, "run": 1}) for c in front.components]
    bays = list(front.bays)
    tower = generate_scaffold(n_bays=1, rakers=[], **opts)
    y_mirror = 2.0 * float(wall_gap) + float(bay_width)  # outer line <-> inner line
    inner = [
        replace(
            c,
            id=f"{c.id.rstrip('0123456789')}{90000 + k}",
            shape=_mirrored(c.shape, y_mirror),
            attrs={**c.attrs, "side": "inner"},
        )
        for k, c in enumerate(tower.components)
        if c.attrs.get("side") == "outer"
        and c.kind in (ComponentKind.GUARDRAIL, ComponentKind.TOE_BOARD)
    ]
    tower = replace(tower, components=(*tower.components, *inner))
    x0 = float(front_bays) * float(bay_length) + TOWER_GAP
    tower = tower.transformed(RigidTransform(translation=np.array([x0, TOWER_SET_OUT, 0.0])))
    new, new_bays, bay_ids, _ = _renumbered(tower, 2, {}, set(), counts, len(bays))
    plan = {
        "kind": "T",
        "front_bays": int(front_bays),
        "tower_x": x0,
        "tower_y": float(wall_gap) + TOWER_SET_OUT,
    }
    meta = {
        "generator": "scaffscan.synth.tower_plan_scaffold",
        "spec": {"front": front.metadata["spec"], "tower": tower.metadata["spec"]},
        "plan": plan,
        "runs": {"1": [b.id for b in front.bays], "2": bay_ids},
    }
    return ScaffoldModel((*comps, *new), (*bays, *new_bays), source=front.source, metadata=meta)


def _mirrored(shape: Any, y_mirror: float) -> Any:
    """A tube or a board mirrored in the plane ``y = y_mirror / 2`` (outer line to inner)."""
    if isinstance(shape, Board):
        c = np.asarray(shape.corners, dtype=float).copy()
        c[:, 1] = y_mirror - c[:, 1]
        return replace(shape, corners=c[::-1])
    a, b = np.asarray(shape.start, dtype=float).copy(), np.asarray(shape.end, dtype=float).copy()
    a[1], b[1] = y_mirror - a[1], y_mirror - b[1]
    return replace(shape, start=a, end=b)


def tower_plan_stations(site: Site) -> FloatArray:
    """Scanner positions for a run and a free tower, shape (k, 3), metres: the run's
    (:func:`default_stations`: in front, 6 to 8 m out, and one on the top lift), and one on
    the tower's top deck, head 1.5 m above it, moved clear of clutter and people."""
    plan = site.model.metadata.get("plan")
    if not isinstance(plan, dict) or plan.get("kind") != "T":
        raise InvalidInputError("tower_plan_stations needs a site built from tower_plan_scaffold")
    heads = [*default_stations(site)]
    decks = [
        c
        for c in site.model.of_kind(ComponentKind.PLATFORM)
        if c.lift is not None and c.attrs.get("run") == 2
    ]
    if decks:
        top = max(decks, key=lambda c: c.lift or 0).shape
        assert isinstance(top, Board)
        centre = np.asarray(top.corners, dtype=float).mean(axis=0)
        caster = RayCaster(site)
        heads.append(clear_spot(caster, centre + np.array([0.0, 0.0, _HEAD])))
    return np.array(heads, dtype=float)


def _plan_scaffold(
    front_bays: int,
    side_bays: int,
    left_bays: int,
    n_lifts: int,
    bay_length: float,
    bay_width: float,
    wall_gap: float,
    *,
    back: bool = False,
) -> ScaffoldModel:
    if int(side_bays) != side_bays or side_bays < 1:
        raise InvalidInputError(f"side_bays must be an integer >= 1; got {side_bays!r}")
    opts: dict[str, Any] = dict(
        n_lifts=n_lifts, bay_length=bay_length, bay_width=bay_width, wall_gap=wall_gap, stair=False
    )
    front = generate_scaffold(n_bays=front_bays, **opts)
    x_end = float(front_bays) * float(bay_length)
    corner_x = x_end - float(wall_gap) - float(bay_width)
    left_x = float(wall_gap) + float(bay_width)
    # the back face: the side runs end on the back run's inner line
    back_y = 2.0 * float(wall_gap) - int(side_bays) * float(bay_length)
    counts = _counts(front)
    comps = [replace(c, attrs={**c.attrs, "run": 1}) for c in front.components]
    bays = list(front.bays)
    runs = {"1": [b.id for b in front.bays]}
    corner = {"right": _upright_at(front, column=front_bays + 1, side_="inner")}
    corner["left"] = _upright_at(front, column=1, side_="inner")
    n_side = int(side_bays) + (int(left_bays) if left_bays else 0)
    back_run: tuple[list[Any], list[Bay], list[str], dict[str, str]] | None = None
    if back:
        rear = generate_scaffold(n_bays=front_bays, **opts)
        turn_back = RigidTransform(
            rotation=np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
            translation=np.array([x_end, back_y, 0.0]),
        )
        rear = rear.transformed(turn_back)
        back_run = _renumbered(rear, 4, {}, set(), counts, len(bays) + n_side)
        ids_back = back_run[3]
        corner["back_right"] = ids_back[_upright_at(rear, column=1, side_="inner")]
        corner["back_left"] = ids_back[_upright_at(rear, column=front_bays + 1, side_="inner")]
    # a closed plan's side runs have no open end (no raker)
    right = generate_scaffold(
        n_bays=int(side_bays), rakers=[] if back else [int(side_bays) + 1], **opts
    ).transformed(
        RigidTransform(
            rotation=np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
            translation=np.array([corner_x, float(wall_gap), 0.0]),
        )
    )
    sides = [(right, {1: corner["right"]})]
    if back:
        sides[0][1][int(side_bays) + 1] = corner["back_right"]
    if left_bays:
        left = generate_scaffold(
            n_bays=int(left_bays), rakers=[] if back else [1], **opts
        ).transformed(
            RigidTransform(
                rotation=np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
                translation=np.array(
                    [left_x, float(wall_gap) - left_bays * float(bay_length), 0.0]
                ),
            )
        )
        shared_left = {int(left_bays) + 1: corner["left"]}
        if back:
            shared_left[1] = corner["back_left"]
        sides.append((left, shared_left))
    for k, (side, at) in enumerate(sides):
        shared = {_upright_at(side, column=col, side_="outer"): up for col, up in at.items()}
        dropped = set().union(*(_doubled(side, col) for col in at))
        new, new_bays, bay_ids, _ = _renumbered(side, k + 2, shared, dropped, counts, len(bays))
        comps += new
        bays += new_bays
        runs[str(k + 2)] = bay_ids
    if back_run is not None:
        comps += back_run[0]
        bays += back_run[1]
        runs["4"] = back_run[2]
    kind = "O" if back else "U" if left_bays else "L"
    plan: dict[str, Any] = {
        "kind": kind,
        "corner_x": corner_x,
        "front_bays": int(front_bays),
        "side_bays": int(side_bays),
    }
    if left_bays:
        plan.update(left_x=left_x, left_bays=int(left_bays))
    if back:
        plan.update(back_y=back_y)
    spec = {"front": front.metadata["spec"], "side": right.metadata["spec"]}
    meta = {
        "generator": f"scaffscan.synth.{kind.lower()}_plan_scaffold",
        "spec": spec,
        "plan": plan,
        "runs": runs,
    }
    return ScaffoldModel(tuple(comps), tuple(bays), source=front.source, metadata=meta)


def _renumbered(
    side: ScaffoldModel,
    run: int,
    shared: dict[str, str],
    dropped: set[str],
    counts: dict[str, int],
    n_bays_before: int,
) -> tuple[list[Any], list[Bay], list[str], dict[str, str]]:
    """A run's components (``run`` in their attrs) and bays with ids numbered on from
    ``counts`` (updated) and bays from ``n_bays_before``: its ``shared`` uprights take the
    ids they map to and its ``dropped`` parts are left out. Returns the components, the bays,
    the bay ids and the id map."""
    ids: dict[str, str] = dict(shared)
    for c in side.components:
        if c.id in dropped or c.id in ids:
            continue
        prefix = c.id.rstrip("0123456789")
        counts[prefix] = counts.get(prefix, 0) + 1
        ids[c.id] = f"{prefix}{counts[prefix]}"
    bay_ids = {b.id: f"B{n_bays_before + m + 1}" for m, b in enumerate(side.bays)}
    comps = []
    for c in side.components:
        if c.id in dropped or c.id in shared:
            continue
        attrs = {a: ids.get(v, v) if isinstance(v, str) else v for a, v in c.attrs.items()}
        comps.append(
            replace(
                c,
                id=ids[c.id],
                bay=None if c.bay is None else bay_ids[c.bay],
                attrs={**attrs, "run": run},
            )
        )
    bays = [_renamed_bay(b, bay_ids, ids) for b in side.bays]
    return comps, bays, list(bay_ids.values()), ids


def l_plan_stations(site: Site) -> FloatArray:
    """Scanner positions following an L, U or closed plan round, shape (k, 3), metres.

    Stations 7 m beyond the front run's outer face (3 m past each end, one for about every
    6 m), 7 m beyond each side run's (and the back run's) outer face likewise, and one on the
    top lift of each run, on its middle bay's deck, head 1.5 m above the ground or the deck;
    each moved clear of clutter and people.
    """
    plan = site.model.metadata.get("plan")
    if not isinstance(plan, dict) or plan.get("kind") not in ("L", "U", "O"):
        raise InvalidInputError(
            "l_plan_stations needs a site built from l_plan_scaffold, u_plan_scaffold or "
            "o_plan_scaffold"
        )
    caster = RayCaster(site)
    front = site.model.metadata["spec"]["front"]
    wg, bw = float(front["wall_gap"]), float(front["bay_width"])
    x_end = float(plan["corner_x"]) + wg + bw
    y_end = wg - int(plan["side_bays"]) * float(front["bay_length"][0])
    heads: list[list[float]] = []
    lines = [(-3.0, x_end + 3.0, "front"), (wg + 3.0, y_end - 3.0, "side")]
    if plan["kind"] in ("U", "O"):
        y_left = wg - int(plan["left_bays"]) * float(front["bay_length"][0])
        lines.append((wg + 3.0, y_left - 3.0, "left"))
    if plan["kind"] == "O":
        lines.append((x_end + 3.0, -3.0, "back"))
    y_back = float(plan.get("back_y", 0.0)) - wg - bw - _STATION_DISTANCE
    for a, b, face in lines:
        k = max(2, math.ceil(abs(b - a) / _STATION_SPACING) + 1)
        for t in np.linspace(a, b, k):
            if face == "front":
                heads.append([float(t), wg + bw + _STATION_DISTANCE, _HEAD])
            elif face == "side":
                heads.append([x_end + _STATION_DISTANCE, float(t), _HEAD])
            elif face == "back":
                heads.append([float(t), y_back, _HEAD])
            else:
                heads.append([-_STATION_DISTANCE, float(t), _HEAD])
    decks = [c for c in site.model.of_kind(ComponentKind.PLATFORM) if c.lift is not None]
    top = max((c.lift for c in decks if c.lift is not None), default=None)
    for run in range(1, len(site.model.metadata.get("runs", {"1": 0, "2": 0})) + 1):
        mine = [c for c in decks if c.lift == top and c.attrs.get("run") == run]
        if mine:
            board = mine[len(mine) // 2].shape
            assert isinstance(board, Board)
            centre = np.asarray(board.corners, dtype=float).mean(axis=0)
            heads.append([float(centre[0]), float(centre[1]), float(centre[2]) + _HEAD])
    return np.array([clear_spot(caster, np.asarray(h, dtype=float)) for h in heads])


def _upright_at(model: ScaffoldModel, *, column: int, side_: str) -> str:
    for c in model.of_kind(ComponentKind.UPRIGHT):
        if c.attrs.get("column") == column and c.attrs.get("side") == side_:
            return c.id
    raise AssertionError(f"no {side_} upright in column {column}")  # pragma: no cover


def _doubled(side: ScaffoldModel, column: int = 1) -> set[str]:
    """Ids of the side run's parts at its corner ``column`` that the front run already has."""
    shared = _upright_at(side, column=column, side_="outer")
    out: set[str] = set()
    for c in side.components:
        plate = c.kind is ComponentKind.BASE_PLATE and c.attrs.get("upright") == shared
        end = c.attrs.get("side") == "end"
        cross = end or c.kind in (ComponentKind.TRANSOM, ComponentKind.RAKER)
        if plate or (cross and c.attrs.get("column") == column):
            out.add(c.id)
    return out


def _counts(model: ScaffoldModel) -> dict[str, int]:
    counts: dict[str, int] = {}
    for c in model.components:
        prefix = c.id.rstrip("0123456789")
        counts[prefix] = max(counts.get(prefix, 0), int(c.id[len(prefix) :]))
    return counts


def _renamed_bay(bay: Bay, bay_ids: dict[str, str], ids: dict[str, str]) -> Bay:
    lifts = tuple(
        replace(lf, platform=None if lf.platform is None else ids.get(lf.platform, lf.platform))
        for lf in bay.lifts
    )
    return replace(
        bay,
        id=bay_ids[bay.id],
        uprights=tuple(ids.get(u, u) for u in bay.uprights),
        lifts=lifts,
    )
