"""Ground that is not flat under a plumb scaffold, and a scaffold that leans as a whole.

:func:`set_on_ground` puts a generated scaffold (plumb and level, its feet at the base height)
on sloped or stepped ground: each base plate moves down onto the ground under its upright and
its jack grows to take up the difference, so the frame itself stays where it was.
:func:`build_site` reads the ground back from ``model.metadata["ground"]`` and meshes it.
:func:`lean_scaffold` turns the whole scaffold (base plates and all) about the foot of its
footprint, as a failed tie or a settled footing would.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, cast

import numpy as np

from scaffscan._validate import check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["ground_height", "lean_scaffold", "set_on_ground"]


def ground_height(ground: dict[str, Any], xy: ArrayLike) -> FloatArray:
    """Height (n,) of the ground ``model.metadata["ground"]`` describes at plan points (n, 2).

    ``z = tan(along) x + tan(across) y + step (x >= step_x) + offset``, metres.
    """
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    z = np.tan(np.radians(ground["slope_along_deg"])) * p[:, 0]
    z = z + np.tan(np.radians(ground["slope_across_deg"])) * p[:, 1]
    if ground.get("step_x") is not None:
        z = z + np.where(p[:, 0] >= ground["step_x"], ground["step_height"], 0.0)
    out: FloatArray = z + ground["offset"]
    return out


def set_on_ground(
    model: ScaffoldModel,
    *,
    slope_along_deg: float = 0.0,
    slope_across_deg: float = 0.0,
    step_x: float | None = None,
    step_height: float = 0.0,
) -> ScaffoldModel:
    """``model`` standing on sloped or stepped ground, its frame unchanged.

    Parameters
    ----------
    model : ScaffoldModel
        From :func:`generate_scaffold` (ground at z = 0, base plates on it).
    slope_along_deg, slope_across_deg : float
        The ground rises this much towards +x (along the façade) and +y (away from the wall),
        degrees, -15 to 15.
    step_x : float, optional
        A step in the ground at x = ``step_x``: beyond it the ground is ``step_height`` metres
        higher (lower where negative; -1 to 1 m).
    step_height : float
        See ``step_x``.

    Returns
    -------
    ScaffoldModel
        The ground is shifted so its highest point under an upright is z = 0 (that jack keeps
        the generator's extension); every other base plate lies on the ground lower down, its
        ``jack_height`` grown by the drop, and each raker's foot meets the ground.
        ``metadata["ground"]`` records the ground (see :func:`ground_height`), which
        :func:`build_site` meshes; the uprights, ledgers, decks and the bays are untouched.

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> m = set_on_ground(generate_scaffold(n_bays=2, n_lifts=1, stair=False), slope_along_deg=4)
    >>> jacks = [c.attrs["jack_height"] for c in m.of_kind("base_plate")]
    >>> round(min(jacks), 3), round(max(jacks), 3)
    (0.144, 0.433)
    """
    along = check_range(slope_along_deg, name="slope_along_deg", low=-15.0, high=15.0)
    across = check_range(slope_across_deg, name="slope_across_deg", low=-15.0, high=15.0)
    step = check_range(step_height, name="step_height", low=-1.0, high=1.0)
    if step_x is None and step != 0.0:
        raise InvalidInputError("step_height needs step_x: where along the façade the step is")
    ground: dict[str, Any] = {
        "slope_along_deg": along,
        "slope_across_deg": across,
        "step_x": None if step_x is None else float(step_x),
        "step_height": step,
        "offset": 0.0,
    }
    plates = model.of_kind(ComponentKind.BASE_PLATE)
    if plates:
        centres = np.array([cast(Board, c.shape).centre[:2] for c in plates])
        ground["offset"] = -float(ground_height(ground, centres).max())
    changed: dict[str, Component] = {}
    for c in plates:
        board = cast(Board, c.shape)
        drop = (
            float(board.corners[:, 2].mean())
            - float(ground_height(ground, board.centre[None, :2])[0])
            - board.thickness
        )
        k = board.corners.copy()
        k[:, 2] -= drop
        jack = float(c.attrs.get("jack_height", 0.0)) + drop
        attrs = {**c.attrs, "jack_height": jack}
        changed[c.id] = replace(c, shape=replace(board, corners=k), attrs=attrs)
    for c in model.of_kind(ComponentKind.RAKER):
        tube = cast(Tube, c.shape)
        lo, hi = (tube.start, tube.end) if tube.start[2] < tube.end[2] else (tube.end, tube.start)
        foot = lo.copy()
        foot[2] = float(ground_height(ground, lo[None, :2])[0])
        changed[c.id] = replace(c, shape=Tube(hi, foot, diameter=tube.diameter))
    out = model.with_components(changed.get(c.id, c) for c in model.components)
    return replace(out, metadata={**model.metadata, "ground": ground})


def lean_scaffold(
    model: ScaffoldModel, *, lean_deg: float, azimuth_deg: float = 90.0
) -> ScaffoldModel:
    """``model`` turned as a whole by ``lean_deg`` about its footprint's foot.

    Parameters
    ----------
    model : ScaffoldModel
        Any scaffold model in the local frame (z up).
    lean_deg : float
        How far the frame leans from plumb, degrees, 0 to 10.
    azimuth_deg : float
        The direction its tops move, from +x towards +y (90: away from the wall, the way a
        scaffold falls when its ties fail), degrees.

    Returns
    -------
    ScaffoldModel
        Every component and bay turned about the horizontal axis across ``azimuth_deg``
        through the footprint's centre at the lowest base-plate level; ``metadata["defects"]``
        gets a ``scaffold_lean`` record (``value`` the lean, degrees; ``components`` the
        uprights).

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> m = lean_scaffold(generate_scaffold(n_bays=1, n_lifts=1, stair=False), lean_deg=2)
    >>> round(m.of_kind("upright")[0].shape.tilt_deg, 6)
    2.0
    """
    lean = check_range(lean_deg, name="lean_deg", low=0.0, high=10.0)
    a = np.radians(float(azimuth_deg))
    ups = model.of_kind(ComponentKind.UPRIGHT)
    pts = np.array([p for c in ups for p in (cast(Tube, c.shape).start, cast(Tube, c.shape).end)])
    if len(pts) == 0:
        raise InvalidInputError("lean_scaffold needs a model with uprights")
    pivot = np.array([*pts[:, :2].mean(axis=0), float(pts[:, 2].min())])
    axis = [-np.sin(a), np.cos(a), 0.0]  # tops move towards the azimuth
    turn = RigidTransform.from_axis_angle_deg(axis, lean)
    move = RigidTransform(translation=pivot) @ turn @ RigidTransform(translation=-pivot)
    out = model.transformed(move)
    record = {
        "defect": "scaffold_lean",
        "bay": None,
        "lift": None,
        "components": [c.id for c in ups],
        "value": lean,
        "unit": "deg",
        "params": {"lean_deg": lean, "azimuth_deg": float(azimuth_deg)},
    }
    defects = [*model.metadata.get("defects", ()), record]
    return replace(out, metadata={**out.metadata, "defects": defects})
