"""Inject known defects into a scaffold model, recording each one as truth.

Every injection returns a new model and appends one record to ``metadata["defects"]``::

    {"defect": "tilted_platform", "bay": "B3", "lift": 2, "components": ["P8"],
     "value": 9.7, "unit": "deg", "params": {"angle_deg": 9.7, "hinge": "outer"}}

``components`` are the ids removed or changed; ``value`` the measured size of the defect (tilt in
degrees, a length in metres, a step count) or ``None`` for a missing component. Changed components
also carry ``attrs["defect"]`` (the latest) and ``attrs["defects"]`` (all, in order).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any, cast

import numpy as np

from scaffscan._validate import check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import rotation_matrix, segment_distance
from scaffscan.model import (
    Bay,
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.typing import FloatArray, RngLike

__all__ = ["DEFECTS", "inject_defect"]

DEFECTS: tuple[str, ...] = (
    "missing_platform",
    "tilted_platform",
    "oversized_bay",
    "missing_toe_board",
    "missing_guardrail",
    "missing_brace",
    "upright_out_of_plumb",
    "extra_stair_step",
    "missing_stair_step",
    "missing_member",
    "moved_upright",
)
"""The defects :func:`inject_defect` knows."""

_PARAMS: dict[str, tuple[str, ...]] = {
    "missing_platform": (),
    "tilted_platform": ("angle_deg", "hinge"),
    "oversized_bay": ("length",),
    "missing_toe_board": ("side",),
    "missing_guardrail": ("rail", "side"),
    "missing_brace": (),
    "upright_out_of_plumb": ("tilt_deg", "azimuth_deg", "upright"),
    "extra_stair_step": (),
    "missing_stair_step": (),
    "missing_member": ("kind",),
    "moved_upright": ("offset", "upright"),
}

_Result = tuple[ScaffoldModel, dict[str, Any]]


def inject_defect(
    model: ScaffoldModel,
    defect: str,
    *,
    rng: RngLike = None,
    bay: str | None = None,
    lift: int | None = None,
    **params: Any,
) -> ScaffoldModel:
    """A copy of ``model`` with one defect, recorded in ``metadata["defects"]``.

    Parameters
    ----------
    model : ScaffoldModel
        Typically from :func:`generate_scaffold`, possibly with defects already (they compose).
    defect : str
        One of :data:`DEFECTS`:

        ``missing_platform``
            Removes one platform; its bay's ``Lift.platform`` becomes ``None``.
        ``tilted_platform``
            Rotates one platform (and its planks) about one of its long edges so that the other
            edge drops; ``angle_deg`` (default 5 to 15), ``hinge`` "inner" or "outer" (the long
            edge nearer to or farther from the wall; for a platform long across the façade,
            the edge at smaller or larger x).
        ``oversized_bay``
            Stretches one working bay to ``length`` metres (default 3.5 to 4.2, longer than any
            standard ledger): everything in it stretches along x, everything beyond moves on.
            ``metadata["spec"]`` follows, with ``standard_sizes`` off.
        ``missing_toe_board``
            Removes one toe-board; ``side`` "outer" or "end" to choose.
        ``missing_guardrail``
            Removes the ``rail`` ("top", "mid" or "both"; default random) on one ``side``
            ("outer" or "end") of one bay and lift.
        ``missing_brace``
            Removes one façade brace.
        ``upright_out_of_plumb``
            Tilts one upright about its foot by ``tilt_deg`` (default 2.5 to 6) towards
            ``azimuth_deg`` (from +x towards +y; default 0 to 180, away from the wall or along
            it); ``upright`` names it. Members attached to it stay where they are.
        ``extra_stair_step``, ``missing_stair_step``
            One flight gets one tread more or fewer over the same footprint and climb, so
            ``rise`` and ``going`` shrink or grow to ``climb / (n_steps + 1)`` and
            ``run / (n_steps + 1)``.
        ``missing_member``
            Removes one tube of ``kind`` ("ledger", "transom", "guardrail", "brace" or
            "upright"; default a random ledger, transom or brace). ``bay`` restricts it to the
            members of that bay (for members shared by two bays, transoms and uprights, those on
            the bay's upright lines), ``lift`` to that lift (ignored for uprights). Nothing else
            changes (a removed upright's base plate stays).
        ``moved_upright``
            Moves one upright (``upright`` names it) along the façade (+x) by ``offset`` metres
            (default +-0.2 to 0.4, less than half the shorter bay beside it minus 0.1 m); the
            ends of the tubes that join it (within 5 cm of its axis: ledgers,
            transoms, guardrails, braces, rakers) and its base plate follow, so those members'
            lengths change, and so do the corners of its bays. Platforms, toe-boards and stairs
            stay. ``value`` is the offset (m); ``components`` the upright first, then the
            members that followed it.
    rng : seed or Generator
        Chooses the target and defaults not given.
    bay, lift : str, int, optional
        Restrict the target to this bay id and lift (ignored where they do not apply: lift for
        uprights and bays).
    **params
        The defect's own options above; others are refused.

    Returns
    -------
    ScaffoldModel

    Raises
    ------
    InvalidInputError
        For an unknown defect or option, or when nothing in the model matches.

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> m = inject_defect(generate_scaffold(n_bays=2, n_lifts=1), "missing_platform",
    ...                   bay="B2", lift=1)
    >>> m.metadata["defects"][0]["components"], m.bay("B2").lifts[0].platform
    (['P2'], None)
    """
    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    if defect not in _HANDLERS:
        raise InvalidInputError(f"unknown defect {defect!r}; expected one of {', '.join(DEFECTS)}")
    unknown = sorted(set(params) - set(_PARAMS[defect]))
    if unknown:
        allowed = ", ".join(_PARAMS[defect]) or "none"
        raise InvalidInputError(
            f"{defect} does not take {', '.join(unknown)}; its options are: {allowed}"
        )
    if bay is not None and not isinstance(bay, str):
        raise InvalidInputError(f"bay must be a bay id such as 'B2'; got {bay!r}")
    if bay is not None:
        model.bay(bay)
    if lift is not None and (isinstance(lift, bool) or int(lift) != lift):
        raise InvalidInputError(f"lift must be an integer; got {lift!r}")
    gen = np.random.default_rng(rng)
    new, record = _HANDLERS[defect](model, gen, bay, None if lift is None else int(lift), params)
    meta = copy.deepcopy(dict(new.metadata))
    meta["defects"] = [*meta.get("defects", []), {"defect": defect, **record}]
    return replace(new, metadata=meta)


def _pick(
    model: ScaffoldModel,
    rng: np.random.Generator,
    kind: ComponentKind,
    what: str,
    bay: str | None,
    lift: int | None,
    keep: Callable[[Component], bool] = lambda c: True,
) -> Component:
    cands = [
        c
        for c in model.of_kind(kind)
        if (bay is None or c.bay == bay) and (lift is None or c.lift == lift) and keep(c)
    ]
    if not cands:
        where = "".join(
            [f" in bay {bay}" if bay else "", f" at lift {lift}" if lift is not None else ""]
        )
        raise InvalidInputError(f"the model has no {what}{where}; choose another bay or lift")
    return cands[int(rng.integers(len(cands)))]


def _without(model: ScaffoldModel, ids: set[str]) -> ScaffoldModel:
    return model.with_components(c for c in model.components if c.id not in ids)


def _with(model: ScaffoldModel, changed: Mapping[str, Component]) -> ScaffoldModel:
    return model.with_components(changed.get(c.id, c) for c in model.components)


def _mark(c: Component, defect: str, **extra: Any) -> dict[str, Any]:
    """Attrs with ``defect`` (the latest) and ``defects`` (all, in order) set."""
    return {**c.attrs, "defect": defect, "defects": [*c.attrs.get("defects", ()), defect], **extra}


def _record(
    c: list[Component] | Component,
    *,
    bay: str | None = None,
    lift: int | None = None,
    value: float | None = None,
    unit: str | None = None,
    **params: Any,
) -> dict[str, Any]:
    comps = c if isinstance(c, list) else [c]
    first = comps[0]
    return {
        "bay": first.bay if bay is None else bay,
        "lift": first.lift if lift is None else lift,
        "components": [x.id for x in comps],
        "value": value,
        "unit": unit,
        "params": params,
    }


def _missing_platform(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    c = _pick(model, rng, ComponentKind.PLATFORM, "platform", bay, lift)
    bays = tuple(
        replace(
            b,
            lifts=tuple(
                replace(lf, platform=None) if lf.platform == c.id else lf for lf in b.lifts
            ),
        )
        for b in model.bays
    )
    return replace(_without(model, {c.id}), bays=bays), _record(c)


def _rotate(points: FloatArray, rot: FloatArray, pivot: FloatArray) -> FloatArray:
    return np.asarray((points - pivot) @ rot.T + pivot)


def _tilted_platform(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    c = _pick(
        model,
        rng,
        ComponentKind.PLATFORM,
        "level platform",
        bay,
        lift,
        keep=lambda c: c.shape.tilt_deg < 0.5,  # type: ignore[union-attr]
    )
    angle = p.get("angle_deg")
    angle = float(rng.uniform(5.0, 15.0)) if angle is None else angle
    angle = check_range(angle, name="angle_deg", low=0.1, high=60.0)
    hinge = p.get("hinge") or ("inner", "outer")[int(rng.integers(2))]
    if hinge not in ("inner", "outer"):
        raise InvalidInputError(f"hinge must be 'inner' or 'outer'; got {hinge!r}")
    board = cast(Board, c.shape)
    k = board.corners
    if np.linalg.norm(k[1] - k[0]) >= np.linalg.norm(k[3] - k[0]):
        edges = [(k[0], k[1]), (k[3], k[2])]
        key = 1  # the long sides run along x: inner is the smaller y
    else:
        edges = [(k[0], k[3]), (k[1], k[2])]
        key = 0
    edges.sort(key=lambda e: float(e[0][key] + e[1][key]))
    a, b = edges[0] if hinge == "inner" else edges[1]
    rot = rotation_matrix(b - a, angle)
    if _rotate(board.centre[None, :], rot, a)[0, 2] > board.centre[2]:
        rot = rotation_matrix(b - a, -angle)
    planks = tuple(replace(q, corners=_rotate(q.corners, rot, a)) for q in board.planks)
    new = Board(_rotate(k, rot, a), board.thickness, planks=planks)
    tilt = round(new.tilt_deg, 6)
    changed = replace(c, shape=new, attrs=_mark(c, "tilted_platform", tilt_deg=tilt))
    rec = _record(c, value=tilt, unit="deg", angle_deg=angle, hinge=hinge)
    return _with(model, {c.id: changed}), rec


def _oversized_bay(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    cands = [b for b in model.bays if b.stair is None and (bay is None or b.id == bay)]
    if not cands:
        raise InvalidInputError(f"the model has no working bay {bay or ''}; choose another bay")
    target = cands[int(rng.integers(len(cands)))]
    c = target.corners
    x0 = float((c[0, 0] + c[3, 0]) / 2)
    x1 = float((c[1, 0] + c[2, 0]) / 2)
    old = x1 - x0
    length = p.get("length")
    length = round(float(rng.uniform(3.5, 4.2)), 2) if length is None else length
    length = check_range(length, name="length", low=old + 0.05, high=20.0)
    k, delta = length / old, length - old

    def fx(pts: FloatArray) -> FloatArray:
        out = np.array(pts, dtype=np.float64)
        x = out[..., 0]
        out[..., 0] = np.where(x <= x0, x, np.where(x >= x1, x + delta, x0 + (x - x0) * k))
        return out

    comps: list[Component] = []
    stretched: list[Component] = []
    for comp in model.components:
        s = comp.shape
        pts = s.axis if isinstance(s, Tube) else s.corners
        # members that span the bay stretch with it; everything else moves as a whole
        spans = bool(pts[:, 0].min() < x0 + 0.1 and pts[:, 0].max() > x1 - 0.1)
        centre = pts.mean(axis=0, keepdims=True)
        move = fx if spans else _translation(fx(centre)[0] - centre[0])
        new_shape: Tube | Board | Stair
        if isinstance(s, Tube):
            a, b = move(s.axis)
            new_shape = replace(s, start=a, end=b)
        elif isinstance(s, Board):
            planks = tuple(replace(q, corners=move(q.corners)) for q in s.planks)
            new_shape = replace(s, corners=move(s.corners), planks=planks)
        else:
            new_shape = replace(s, corners=move(s.corners))
        if spans:
            comp = replace(comp, shape=new_shape, attrs=_mark(comp, "oversized_bay"))
            stretched.append(comp)
        else:
            comp = replace(comp, shape=new_shape)
        comps.append(comp)
    bays = tuple(replace(b, corners=fx(b.corners)) for b in model.bays)
    meta = copy.deepcopy(dict(model.metadata))
    spec = meta.get("spec")
    if isinstance(spec, dict) and "bay_length" in spec:
        j = [b.id for b in model.bays].index(target.id)
        if spec.get("stair") and spec.get("stair_position") == "start":
            j -= 1
        spec["bay_length"][j] = float(length)
        spec["standard_sizes"] = False
    new = replace(model, components=tuple(comps), bays=bays, metadata=meta)
    rec = {
        "bay": target.id,
        "lift": None,
        "components": [s.id for s in stretched],
        "value": float(length),
        "unit": "m",
        "params": {"length": float(length), "was": round(old, 6)},
    }
    return new, rec


def _translation(offset: FloatArray) -> Callable[[FloatArray], FloatArray]:
    def move(pts: FloatArray) -> FloatArray:
        return np.asarray(pts + offset)

    return move


def _missing_toe_board(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    side = p.get("side")
    if side not in (None, "outer", "end"):
        raise InvalidInputError(f"side must be 'outer' or 'end'; got {side!r}")
    c = _pick(
        model,
        rng,
        ComponentKind.TOE_BOARD,
        "toe-board" if side is None else f"{side} toe-board",
        bay,
        lift,
        keep=lambda c: side is None or c.attrs.get("side") == side,
    )
    return _without(model, {c.id}), _record(c, side=c.attrs.get("side"))


def _missing_guardrail(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    rail = p.get("rail") or ("top", "mid", "both")[int(rng.integers(3))]
    if rail not in ("top", "mid", "both"):
        raise InvalidInputError(f"rail must be 'top', 'mid' or 'both'; got {rail!r}")
    side = p.get("side")
    if side not in (None, "outer", "end"):
        raise InvalidInputError(f"side must be 'outer' or 'end'; got {side!r}")
    wanted = {"top", "mid"} if rail == "both" else {rail}
    c = _pick(
        model,
        rng,
        ComponentKind.GUARDRAIL,
        f"{rail} guardrail" + ("" if side is None else f" on the {side} side"),
        bay,
        lift,
        keep=lambda c: (
            c.attrs.get("rail") in wanted and (side is None or c.attrs.get("side") == side)
        ),
    )
    group = [
        g
        for g in model.of_kind(ComponentKind.GUARDRAIL)
        if g.bay == c.bay
        and g.lift == c.lift
        and g.attrs.get("side") == c.attrs.get("side")
        and g.attrs.get("rail") in wanted
    ]
    rec = _record(group, rail=rail, side=c.attrs.get("side"))
    return _without(model, {g.id for g in group}), rec


def _missing_brace(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    c = _pick(model, rng, ComponentKind.BRACE, "brace", bay, lift)
    return _without(model, {c.id}), _record(c)


def _pick_upright(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, uid: str | None
) -> Component:
    """The upright ``uid`` names, else a random one (of ``bay`` where given)."""
    if uid is not None:
        c = model[uid]
        if c.kind is not ComponentKind.UPRIGHT:
            raise InvalidInputError(f"{uid} is a {c.kind.value}, not an upright")
        return c
    ids = set(model.bay(bay).uprights) if bay is not None else None
    return _pick(
        model,
        rng,
        ComponentKind.UPRIGHT,
        "upright",
        None,
        None,
        keep=lambda c: ids is None or c.id in ids,
    )


def _upright_out_of_plumb(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    c = _pick_upright(model, rng, bay, p.get("upright"))
    tilt = p.get("tilt_deg")
    tilt = float(rng.uniform(2.5, 6.0)) if tilt is None else tilt
    tilt = check_range(tilt, name="tilt_deg", low=0.0, high=45.0)
    az = p.get("azimuth_deg")
    az = float(rng.uniform(0.0, 180.0)) if az is None else float(az)
    tube = cast(Tube, c.shape)
    t, a = np.radians(tilt), np.radians(az)
    d = np.array([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)])
    new = replace(tube, end=tube.start + tube.length * d)
    measured = round(new.tilt_deg, 6)
    changed = replace(c, shape=new, attrs=_mark(c, "upright_out_of_plumb", tilt_deg=measured))
    owner = bay or next((b.id for b in model.bays if c.id in b.uprights), None)
    rec = _record(c, bay=owner, value=measured, unit="deg", tilt_deg=tilt, azimuth_deg=az)
    return _with(model, {c.id: changed}), rec


def _stair_step(change: int) -> Callable[..., _Result]:
    name = "extra_stair_step" if change > 0 else "missing_stair_step"

    def handler(
        model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
    ) -> _Result:
        c = _pick(
            model,
            rng,
            ComponentKind.STAIR,
            "stair flight" + ("" if change > 0 else " with two or more treads"),
            bay,
            lift,
            keep=lambda c: c.shape.n_steps + change >= 1,  # type: ignore[union-attr]
        )
        s = cast(Stair, c.shape)
        k = s.corners
        climb = float(k[3, 2] - k[0, 2])
        run = float(np.linalg.norm((k[3] - k[0])[:2]))
        n = s.n_steps + change
        new = Stair(k, n_steps=n, rise=climb / (n + 1), going=run / (n + 1))
        attrs = _mark(c, name, was_n_steps=s.n_steps)
        if "tread_size" in attrs:
            size = list(attrs["tread_size"])
            size[1] = 0.9 * new.going
            attrs["tread_size"] = size
        changed = replace(c, shape=new, attrs=attrs)
        rec = _record(c, value=n, unit="steps", was=s.n_steps, rise=new.rise, going=new.going)
        return _with(model, {c.id: changed}), rec

    return handler


_MEMBER_KINDS = ("ledger", "transom", "guardrail", "brace", "upright")
_JOIN_DISTANCE = 0.05
"""A tube end within this of an upright's axis joins it, metres."""


def _bay_members(model: ScaffoldModel, bay: str) -> set[str]:
    """Ids of the tubes on a bay: its own members, and shared ones on its upright lines."""
    b = model.bay(bay)
    ups = set(b.uprights)
    cols = {model[u].attrs.get("column") for u in ups if u in model}
    out = set(ups)
    for c in model.components:
        shared = c.bay is None and c.kind is ComponentKind.TRANSOM
        if c.bay == bay or (shared and c.attrs.get("column") in cols):
            out.add(c.id)
    return out


def _owner_bay(model: ScaffoldModel, c: Component) -> str | None:
    if c.bay is not None:
        return c.bay
    if c.kind is ComponentKind.UPRIGHT:
        return next((b.id for b in model.bays if c.id in b.uprights), None)
    col = c.attrs.get("column")
    for b in model.bays:
        cols = {model[u].attrs.get("column") for u in b.uprights if u in model}
        if col is not None and col in cols:
            return b.id
    return None


def _missing_member(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    kind = p.get("kind")
    if kind is not None and kind not in _MEMBER_KINDS:
        raise InvalidInputError(f"kind must be one of {', '.join(_MEMBER_KINDS)}; got {kind!r}")
    on_bay = None if bay is None else _bay_members(model, bay)

    def keep(c: Component) -> bool:
        return (on_bay is None or c.id in on_bay) and (
            lift is None or c.kind is ComponentKind.UPRIGHT or c.lift == lift
        )

    kinds = [kind] if kind is not None else ["ledger", "transom", "brace"]
    present = [k for k in kinds if any(keep(c) for c in model.of_kind(k))]
    if not present:
        where = "".join(
            [f" in bay {bay}" if bay else "", f" at lift {lift}" if lift is not None else ""]
        )
        raise InvalidInputError(
            f"the model has no {' or '.join(kinds)}{where}; choose another kind, bay or lift"
        )
    chosen = present[int(rng.integers(len(present)))]
    c = _pick(model, rng, ComponentKind(chosen), chosen, None, None, keep=keep)
    owner = bay or _owner_bay(model, c)
    lift_of = None if c.kind is ComponentKind.UPRIGHT else c.lift
    rec = _record(c, bay=owner, lift=lift_of, kind=chosen)
    rec["lift"] = lift_of
    return _without(model, {c.id}), rec


def _moved_upright(
    model: ScaffoldModel, rng: np.random.Generator, bay: str | None, lift: int | None, p: Any
) -> _Result:
    c = _pick_upright(model, rng, bay, p.get("upright"))
    beside = [b.length for b in model.bays if c.id in b.uprights]
    room = (min(beside) if beside else 1.0) / 2 - 0.1
    offset = p.get("offset")
    if offset is None:
        offset = float(rng.uniform(0.2, 0.4)) * (1.0 if rng.random() < 0.5 else -1.0)
        offset = float(np.clip(offset, -room, room))
    offset = check_range(offset, name="offset", low=-room, high=room)
    if abs(offset) < 1e-3:
        raise InvalidInputError(f"offset must be at least 1 mm; got {offset!r}")
    tube = cast(Tube, c.shape)
    shift = np.array([float(offset), 0.0, 0.0])
    changed: dict[str, Component] = {
        c.id: replace(
            c,
            shape=replace(tube, start=tube.start + shift, end=tube.end + shift),
            attrs=_mark(c, "moved_upright", offset=float(offset)),
        )
    }
    followers: list[Component] = []
    for m in model.components:
        s = m.shape
        if m.id == c.id:
            continue
        if m.kind is ComponentKind.BASE_PLATE and m.attrs.get("upright") == c.id:
            plate = cast(Board, s)
            changed[m.id] = replace(m, shape=replace(plate, corners=plate.corners + shift))
            continue
        if not isinstance(s, Tube) or m.kind is ComponentKind.UPRIGHT:
            continue
        near = segment_distance(s.axis, tube.start, tube.end) <= _JOIN_DISTANCE
        if not near.any():
            continue
        a = s.start + shift if near[0] else s.start
        e = s.end + shift if near[1] else s.end
        moved = replace(m, shape=replace(s, start=a, end=e), attrs=_mark(m, "moved_upright"))
        changed[m.id] = moved
        followers.append(moved)
    bays: list[Bay] = []
    for bb in model.bays:
        if c.id in bb.uprights:
            corners = np.array(bb.corners)
            corners[bb.uprights.index(c.id)] += shift
            bb = replace(bb, corners=corners)
        bays.append(bb)
    owner = bay or _owner_bay(model, c)
    rec = _record(
        [c, *followers],
        bay=owner,
        value=float(offset),
        unit="m",
        offset=float(offset),
        upright=c.id,
    )
    rec["lift"] = None
    return replace(_with(model, changed), bays=tuple(bays)), rec


_HANDLERS: dict[str, Callable[..., _Result]] = {
    "missing_platform": _missing_platform,
    "tilted_platform": _tilted_platform,
    "oversized_bay": _oversized_bay,
    "missing_toe_board": _missing_toe_board,
    "missing_guardrail": _missing_guardrail,
    "missing_brace": _missing_brace,
    "upright_out_of_plumb": _upright_out_of_plumb,
    "extra_stair_step": _stair_step(+1),
    "missing_stair_step": _stair_step(-1),
    "missing_member": _missing_member,
    "moved_upright": _moved_upright,
}
