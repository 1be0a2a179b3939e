"""Sheeting and debris netting hung on the scaffold, as components of their own.

:func:`scaffscan.detect.find_surfaces` finds every large vertical surface; those that stand at
least ``SurfaceParams.sheet_min_height`` tall and pass within ``SurfaceParams.sheet_reach`` of
a member (in plan: an upright, or a ledger, transom or rail where the uprights at its edges are
hidden) are the scaffold's sheeting: a tarpaulin, debris netting or a hoarding
fixed to it. Each becomes a ``sheeting`` component whose shape is its outline (a vertical
:class:`~scaffscan.model.Board` of thickness 0, the extent of its points), with ``attrs``
``face`` (``"outer"``, ``"inner"`` or ``"end"``: which face of the scaffold it hangs on, from
the façade frame of the uprights; ``""`` where fewer than three uprights were seen, when every
tall surface counts, as it may hide the whole scaffold), ``width`` and ``height``. Nothing
behind a sheet is claimed from it: members there are reported only where points show them
(netting lets some through).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np

from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._surface_params import SurfaceParams
from scaffscan.detect._surfaces import Surface
from scaffscan.model import Board, Component, ComponentKind, Tube
from scaffscan.typing import FloatArray

__all__ = ["sheeting_components"]


def sheeting_components(
    surfaces: Sequence[Surface],
    members: Sequence[Component],
    *,
    params: SurfaceParams | None = None,
) -> list[Component]:
    """The surfaces that are the scaffold's sheeting, as ``sheeting`` components ``SH1``, ...

    Parameters
    ----------
    surfaces : sequence of Surface
        From :func:`find_surfaces`, in the levelled frame.
    members : sequence of Component
        The tube components with roles (:func:`assign_roles`): the uprights place the sheets.
    params : SurfaceParams, optional

    Returns
    -------
    list of Component
        Ordered along the façade (the uprights' principal direction in plan).

    Examples
    --------
    >>> from scaffscan.detect._surfaces import Surface
    >>> outline = np.array([[0, 1.2, 0], [4, 1.2, 0], [4, 1.2, 3], [0, 1.2, 3.0]])
    >>> sheet = Surface(np.arange(500), outline, np.array([0, 1.0, 0]), 0.002)
    >>> ups = [Component(f"U{i}", "upright", Tube([x, y, 0.1], [x, y, 3]), attrs={"side": s})
    ...        for i, (x, y, s) in enumerate([(0, .3, "inner"), (2, .3, "inner"),
    ...                                       (0, 1.03, "outer"), (2, 1.03, "outer")])]
    >>> [(c.id, c.attrs["face"]) for c in sheeting_components([sheet], ups)]
    [('SH1', 'outer')]
    """
    prm = check_params_type(params, SurfaceParams)
    ups = [c for c in members if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    if not surfaces:
        return []
    if len(ups) < 3:  # no scaffold seen to relate them to: every tall surface may hide one
        feet = np.concatenate([sf.outline[:2, :2] for sf in surfaces])
        return _components(
            [(sf, "") for sf in surfaces if sf.height >= prm.sheet_min_height], _along(feet)
        )
    feet = np.array([cast(Tube, c.shape).centre[:2] for c in ups])
    along = _along(feet)
    across = np.array([-along[1], along[0]])
    outer = [feet[i] for i, c in enumerate(ups) if c.attrs.get("side") == "outer"]
    inner = [feet[i] for i, c in enumerate(ups) if c.attrs.get("side") == "inner"]
    if (
        outer
        and inner
        and float(np.mean(outer, axis=0) @ across) < float(np.mean(inner, axis=0) @ across)
    ):
        across = -across
    t_feet = feet @ across
    near = _member_samples(members)
    top = max(float(max(cast(Tube, c.shape).start[2], cast(Tube, c.shape).end[2])) for c in ups)
    kept: list[tuple[Surface, str]] = []
    for sf in surfaces:
        if sf.height < prm.sheet_min_height:
            continue
        a, b = sf.outline[0, :2], sf.outline[1, :2]
        if _segment_distance(near, a, b).min() > prm.sheet_reach:
            continue
        face = _face(sf, along, across, t_feet)
        if face != "outer" and sf.outline[:, 2].max() > top + prm.sheet_above:
            continue  # a building's face, on the wall side or round its corner
        kept.append((sf, face))
    return _components(kept, along)


def _components(kept: list[tuple[Surface, str]], along: FloatArray) -> list[Component]:
    """The sheets as components ``SH1``, ... in order along the façade."""
    kept = sorted(kept, key=lambda k: float(k[0].outline[:2, :2].mean(axis=0) @ along))
    return [
        Component(
            f"SH{n}",
            ComponentKind.SHEETING,
            Board(sf.outline, thickness=0.0),
            n_points=len(sf.points),
            confidence=1.0,
            attrs={"face": face, "width": round(sf.width, 3), "height": round(sf.height, 3)},
        )
        for n, (sf, face) in enumerate(kept, start=1)
    ]


def _member_samples(members: Sequence[Component]) -> FloatArray:
    """Plan points (m, 2) every 0.25 m along the axes of the members with a tube role (the
    uprights at a sheet's edges may be hidden, the ledgers behind it are not all)."""
    pts = []
    for c in members:
        if not isinstance(c.shape, Tube):
            continue
        t = c.shape
        k = max(2, int(np.linalg.norm(t.end[:2] - t.start[:2]) / 0.25) + 1)
        f = np.linspace(0.0, 1.0, k)[:, None]
        pts.append(t.start[:2] + f * (t.end[:2] - t.start[:2]))
    return np.concatenate(pts)


def _along(feet: FloatArray) -> FloatArray:
    """The uprights' principal plan direction (2,), pointing towards +x."""
    if len(feet) < 2:
        return np.array([1.0, 0.0])
    _, _, vt = np.linalg.svd(feet - feet.mean(axis=0), full_matrices=False)
    a = np.asarray(vt[0], dtype=np.float64)
    if a[0] < -1e-9 or (abs(a[0]) <= 1e-9 and a[1] < 0):
        a = -a
    return a


def _face(sf: Surface, along: FloatArray, across: FloatArray, t_feet: FloatArray) -> str:
    """Which face of the scaffold the surface hangs on: ``end`` where it runs across the façade,
    else ``outer`` or ``inner`` by which side of the upright lines' middle it stands."""
    n = sf.normal[:2] / max(float(np.linalg.norm(sf.normal[:2])), 1e-12)
    if abs(float(n @ along)) > abs(float(n @ across)):
        return "end"
    t = float(sf.outline[:2, :2].mean(axis=0) @ across)
    return "outer" if t >= float((t_feet.min() + t_feet.max()) / 2) else "inner"


def _segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Plan distance (m,) of points ``p`` (m, 2) from the segment a-b."""
    d = b - a
    t = np.clip(((p - a) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + t[:, None] * d), axis=1))
