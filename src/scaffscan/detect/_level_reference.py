"""Gravity first: measure the uprights, the decks and the ground against the input's vertical
and choose the vertical the scan is levelled on.

Terrestrial scanners level themselves (dual-axis compensators) and SLAM maps carry the IMU's
gravity, so the input's z (or the input axis nearest the data's vertical) is taken as vertical
unless the data says the cloud itself is tilted. Three situations look alike to a levelling
that trusts one reference:

1. sloped or stepped ground under a plumb, level scaffold: the structure agrees with the
   input, the ground does not (``sloped_ground``; the input is kept);
2. a scaffold that leans as a whole on a levelled cloud: the ground agrees with the input, the
   structure does not (``leaning_structure``; the input is kept, so the rules see the lean);
3. a cloud that is not levelled: the structure and the ground agree with each other and both
   disagree with the input (``unlevelled_cloud``; levelled on the structure).

Every threshold is a field of :class:`~scaffscan.detect.LevelParams`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from scaffscan.detect._features import Features, point_features
from scaffscan.detect._level_geometry import _across, _voxel_first
from scaffscan.detect._level_params import LevelParams
from scaffscan.detect._level_vertical import _dominant_axis, _layers
from scaffscan.typing import FloatArray

__all__ = [
    "LEVEL_MODES",
    "LevelRecord",
    "Measured",
    "Plane",
    "angle_deg",
    "choose_vertical",
    "measure_verticals",
]

LevelMode = Literal["input", "structure", "auto"]
LEVEL_MODES: tuple[str, ...] = ("input", "structure", "auto")
"""What ``level_cloud(reference=...)`` accepts."""

_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Plane:
    """A plane ``normal . p = offset`` (normal unit, pointing up), its rms and support."""

    normal: FloatArray
    offset: float
    rms: float
    count: int

    def height(self, xy: FloatArray) -> FloatArray:
        """z (n,) of the plane over plan points (n, 2)."""
        n = self.normal
        out: FloatArray = (self.offset - xy[:, 0] * n[0] - xy[:, 1] * n[1]) / n[2]
        return out


@dataclass(frozen=True)
class Measured:
    """The verticals measured in one frame (unit vectors (3,), +z side up; ``None``: not
    measured) and what they rest on."""

    uprights: FloatArray | None
    n_runs: int
    decks: FloatArray | None
    n_deck_points: int
    ground: Plane | None
    mids: FloatArray
    """The upright runs' mean points (k, 3)."""


@dataclass(frozen=True)
class LevelRecord:
    """What levelling measured against gravity, the vertical it chose and why.

    The angles (degrees) are each vertical's angle from the input's vertical, ``None`` where
    it was not measured; ``correction_deg`` is the angle the cloud was turned by beyond the
    input's own axes. The ground's slope is measured in the local levelled frame: rising along
    +x (the façade) and +y (away from the wall), signed.
    """

    mode: str
    reference: str
    situation: str
    why: str
    uprights_deg: float | None
    decks_deg: float | None
    ground_deg: float | None
    correction_deg: float
    n_upright_runs: int
    ground_slope_along_deg: float | None = None
    ground_slope_across_deg: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON types, angles rounded to 0.001 degrees."""

        def r(v: float | None) -> float | None:
            return None if v is None else round(float(v), 3)

        return {
            "mode": self.mode,
            "reference": self.reference,
            "situation": self.situation,
            "why": self.why,
            "angles_deg": {
                "uprights": r(self.uprights_deg),
                "decks": r(self.decks_deg),
                "ground": r(self.ground_deg),
                "correction": r(self.correction_deg),
            },
            "ground_slope_deg": {
                "along": r(self.ground_slope_along_deg),
                "across": r(self.ground_slope_across_deg),
            },
            "n_upright_runs": self.n_upright_runs,
        }


def angle_deg(a: FloatArray, b: FloatArray) -> float:
    """The angle between two unit directions (sign-free), degrees."""
    return float(np.degrees(np.arccos(np.clip(abs(float(a @ b)), -1.0, 1.0))))


def _up(v: FloatArray) -> FloatArray:
    v = v / np.linalg.norm(v)
    out: FloatArray = v if v[2] >= 0 else -v
    return out


# ------------------------------------------------------------------------------ measuring
def measure_verticals(
    p: FloatArray,
    f: Features,
    sample: FloatArray,
    *,
    voxel: float,
    base: float | None,
    no_ground: bool,
    gen: np.random.Generator,
    prm: LevelParams,
) -> Measured:
    """The uprights' common direction, the decks' normal and the ground plane of the frame
    sample ``p`` (n, 3; ``f`` its features) and the finer ``sample`` (m, 3) the uprights and
    decks are measured on (thinned to ``prm.structure_voxel``), all in a frame whose z is near
    the vertical; ``voxel`` is the frame sample's voxel, metres.

    ``base`` is the uprights' lowest common base (z), where known; with ``no_ground`` no
    ground plane is fitted.
    """
    ground = None if no_ground else _ground_plane(p, f, gen, prm)
    # the structure on a finer sample than the frame's (a tube is lost on its coarse voxels):
    # the points off the ground, thinned to structure_voxel (grown until few enough)
    q = sample
    if ground is not None:
        q = q[q[:, 2] - ground.height(q[:, :2]) > prm.feet_band]
    v = max(prm.structure_voxel, voxel / 4)
    fine = q[_voxel_first(q, v)] if len(q) else q
    while len(fine) > prm.max_structure:
        v *= prm.coarse_growth
        fine = fine[_voxel_first(fine, v)]
    if len(fine) < prm.min_points:
        return Measured(None, 0, None, 0, ground, np.zeros((0, 3)))
    ff = point_features(fine, k=prm.neighbours)
    up, n_runs, mids = _upright_axis(fine, ff, ground, v, prm)
    decks, n_deck = _deck_normal(fine, ff, ground, base, mids, prm)
    return Measured(up, n_runs, decks, n_deck, ground, mids)


def _ground_plane(
    p: FloatArray, f: Features, gen: np.random.Generator, prm: LevelParams
) -> Plane | None:
    """The ground: RANSAC over plan cells' lowest layers of upward-facing points, then a
    trimmed plane fit of the points near it; ``None`` with too few cells."""
    cos = np.cos(np.radians(prm.plumb_search_deg))
    up = (f.planarity > prm.min_planarity) & (np.abs(f.normal[:, 2]) > cos)
    q = p[up]
    if len(q) < prm.min_points:
        return None
    cell = np.floor(q[:, :2] / prm.ground_fit_cell).astype(np.int64)
    _, inv = np.unique(cell, axis=0, return_inverse=True)
    inv = inv.ravel()
    m = int(inv.max()) + 1
    zmin = np.full(m, np.inf)
    np.minimum.at(zmin, inv, q[:, 2])
    layer = q[:, 2] < zmin[inv] + prm.ground_fit_layer
    cnt = np.bincount(inv[layer], minlength=m)
    mean = np.c_[[np.bincount(inv[layer], weights=q[layer, i], minlength=m) for i in range(3)]].T
    ok = cnt >= 3
    if ok.sum() < prm.min_ground_cells:
        return None
    c = mean[ok] / cnt[ok, None]
    best, best_n = None, -1
    for _ in range(prm.ground_fit_tries):
        tri = c[gen.choice(len(c), 3, replace=False)]
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        norm = float(np.linalg.norm(n))
        if norm < 1e-9:
            continue
        n = _up(n / norm)
        if n[2] < cos:
            continue
        inl = np.abs((c - tri[0]) @ n) < prm.ground_fit_band
        # the most cells; of as many, the lower plane (a deck is never under the ground)
        k = int(inl.sum())
        if k > best_n:
            best, best_n = inl, k
    if best is None or best_n < prm.min_ground_cells:
        return None
    n, d = _plane_fit(c[best])
    # refine on the points near it
    sel = np.abs(q @ n - d) < prm.ground_fit_band
    rms = prm.ground_fit_band
    count = int(sel.sum())
    for _ in range(2):
        if sel.sum() < prm.min_points:
            break
        n, d = _plane_fit(q[sel])
        r = q @ n - d
        rms = float(np.sqrt(np.mean(r[sel] ** 2)))
        count = int(sel.sum())
        sel = np.abs(r) < max(prm.trim_sigmas * rms, prm.trim_min)
    if best_n < prm.min_ground_cells:
        return None
    return Plane(n, float(d), rms, count)


def _plane_fit(q: FloatArray) -> tuple[FloatArray, float]:
    """Least-squares plane of ``q`` (k, 3): unit normal (up) and offset."""
    c = q.mean(axis=0)
    _w, vec = np.linalg.eigh(np.cov((q - c).T))
    n = _up(vec[:, 0])
    return n, float(n @ c)


def _upright_axis(
    p: FloatArray,
    f: Features,
    ground: Plane | None,
    voxel: float,
    prm: LevelParams,
) -> tuple[FloatArray | None, int, FloatArray]:
    """The uprights' common direction (the median tilt of the long vertical runs, each a line
    a trimmed line fit), the number of runs and their mean points (k, 3)."""
    lin = (f.linearity > prm.min_linearity) & (
        np.abs(f.direction[:, 2]) > np.cos(np.radians(prm.plumb_search_deg))
    )
    if ground is not None:
        lin &= p[:, 2] - ground.height(p[:, :2]) > prm.feet_band
    if lin.sum() < prm.min_points:
        return None, 0, np.zeros((0, 3))
    a = _dominant_axis(f.direction[lin], _Z, prm.plumb_search_deg, prm)
    if a is None:
        return None, 0, np.zeros((0, 3))
    a = _up(a)
    mids = np.zeros((0, 3))
    n_runs = 0
    for _ in range(2):
        near = lin & (np.abs(f.direction @ a) > np.cos(np.radians(prm.near_deg)))
        dirs, mids = _run_lines(p[near], a, voxel, prm)
        n_runs = len(dirs)
        if n_runs < prm.min_upright_runs:
            return None, n_runs, mids
        b, c = _across(a)
        tilt = np.c_[dirs @ b, dirs @ c] / (dirs @ a)[:, None]
        tb, tc = np.median(tilt, axis=0)
        a = _up(a + tb * b + tc * c)
    return a, n_runs, mids


def _run_lines(
    q: FloatArray, a: FloatArray, voxel: float, prm: LevelParams
) -> tuple[FloatArray, FloatArray]:
    """Directions (k, 3) and mean points (k, 3) of the runs of ``q`` along ``a`` longer than
    ``prm.long_run`` (one per cell across ``a``, 1.5 ``prm.run_cell`` or two voxels wide, no
    sparser than one point per ``max(prm.run_spacing, 2 voxel)``), each a trimmed line fit."""
    if len(q) < 5:
        return np.zeros((0, 3)), np.zeros((0, 3))
    b, c = _across(a)
    t = q @ a
    width = max(1.5 * prm.run_cell, 2 * voxel)
    spacing = max(prm.run_spacing, 2 * voxel)
    cell = np.floor(np.c_[q @ b, q @ c] / width).astype(np.int64)
    _, inv = np.unique(cell, axis=0, return_inverse=True)
    inv = inv.ravel()
    dirs, mids = [], []
    order = np.argsort(inv, kind="stable")
    bounds = np.flatnonzero(np.diff(inv[order])) + 1
    for idx in np.split(order, bounds):
        ext = float(np.ptp(t[idx])) if len(idx) else 0.0
        if ext < prm.long_run or len(idx) < ext / spacing:
            continue
        pts = q[idx]
        d, mid = _line(pts, a)
        for _ in range(2):  # trimmed: points off the line (a node, a neighbour) leave
            off = pts - mid
            r = np.linalg.norm(off - np.outer(off @ d, d), axis=1)
            keep = r < max(prm.trim_sigmas * float(np.sqrt(np.mean(r**2))), prm.trim_min)
            if keep.sum() < max(5, ext / spacing):
                break
            pts = pts[keep]
            d, mid = _line(pts, a)
        dirs.append(d)
        mids.append(mid)
    return np.array(dirs).reshape(-1, 3), np.array(mids).reshape(-1, 3)


def _line(q: FloatArray, a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The principal direction (signed along ``a``) and mean point of ``q`` (k, 3)."""
    mid = q.mean(axis=0)
    _w, vec = np.linalg.eigh(np.cov((q - mid).T))
    d = vec[:, 2] * np.sign(vec[:, 2] @ a or 1.0)
    return d, mid


def _deck_normal(
    p: FloatArray,
    f: Features,
    ground: Plane | None,
    base: float | None,
    mids: FloatArray,
    prm: LevelParams,
) -> tuple[FloatArray | None, int]:
    """The decks' common normal: the upward-facing plane points well above the ground within
    the uprights' plan, a trimmed plane fitted to each level of them, the fits weighted by
    their points."""
    if len(mids) < prm.min_upright_runs:
        return None, 0
    cos = np.cos(np.radians(prm.plumb_search_deg))
    sel = (f.planarity > prm.min_planarity) & (np.abs(f.normal[:, 2]) > cos)
    if ground is not None:
        sel &= p[:, 2] - ground.height(p[:, :2]) > prm.deck_min_height
    elif base is not None:
        sel &= p[:, 2] > base + prm.deck_min_height
    lo = mids[:, :2].min(axis=0) - prm.plan_margin
    hi = mids[:, :2].max(axis=0) + prm.plan_margin
    sel &= ((p[:, :2] >= lo) & (p[:, :2] <= hi)).all(axis=1)
    if sel.sum() < prm.min_deck_points:
        return None, int(sel.sum())
    n0 = _dominant_axis(f.normal[sel], _Z, prm.plumb_search_deg, prm)
    if n0 is None:
        return None, int(sel.sum())
    n0 = _up(n0)
    close = sel & (np.abs(f.normal @ n0) > np.cos(np.radians(prm.near_deg)))
    q = p[close]
    t = q @ n0
    acc = np.zeros(3)
    total = 0
    for level in _layers(t, prm):
        on = q[np.abs(t - level) < prm.layer_band]
        if len(on) < prm.min_points:
            continue
        n, d = _plane_fit(on)
        for _ in range(2):  # trimmed: what stands on the deck or hangs under it leaves
            r = on @ n - d
            rms = float(np.sqrt(np.mean(r**2)))
            keep = np.abs(r) < max(prm.trim_sigmas * rms, prm.trim_min)
            if keep.sum() < prm.min_points:
                break
            on = on[keep]
            n, d = _plane_fit(on)
        if angle_deg(n, n0) > prm.near_deg:
            continue
        acc += len(on) * n
        total += len(on)
    if total < prm.min_deck_points:
        return None, total
    return _up(acc), total


# ------------------------------------------------------------------------------ choosing
def choose_vertical(
    m: Measured, axis: FloatArray, mode: str, prm: LevelParams
) -> tuple[FloatArray, LevelRecord]:
    """The vertical (unit (3,), in the frame of ``m``) the scan is levelled on, and the record.

    ``axis`` is the input's vertical in that frame. ``mode``: ``input`` keeps it, ``structure``
    takes the structure's (the uprights' and the decks' mean; the ground where it is within
    ``prm.ground_refine_deg`` of it), ``auto`` takes the structure's only where the structure
    and the ground agree with each other (``prm.agree_deg``) and both disagree with the input
    by more than that, or, without ground, where the structure disagrees with the input by
    more than ``prm.max_lean_deg``.
    """
    axis = _up(axis)
    ang = {
        k: (None if v is None else angle_deg(v, axis))
        for k, v in (("uprights", m.uprights), ("decks", m.decks))
    }
    g = m.ground.normal if m.ground is not None else None
    ang["ground"] = None if g is None else angle_deg(g, axis)
    struct = _structure(m)
    tol = prm.agree_deg
    situation, why = "level", ""
    use_structure = False
    if struct is None:
        situation = "no_structure"
        why = "neither the uprights nor the decks could be measured"
    else:
        s_ang = angle_deg(struct, axis)
        s_ok = s_ang <= tol
        if g is None:
            use_structure = s_ang > prm.max_lean_deg
            situation = (
                "level" if s_ok else "unlevelled_cloud" if use_structure else "leaning_structure"
            )
            why = f"no ground seen; the structure is {s_ang:.2f}° off the input's vertical" + (
                f" (more than {prm.max_lean_deg:g}°: the cloud is not levelled)"
                if use_structure
                else ""
            )
        else:
            g_ang = angle_deg(g, axis)
            sg = angle_deg(struct, g)
            if s_ok and g_ang <= tol:
                situation, why = "level", "the structure and the ground agree with the input"
            elif s_ok:
                situation = "sloped_ground"
                why = (
                    f"the structure agrees with the input; the ground slopes {g_ang:.2f}° under it"
                )
            elif sg <= tol:
                situation, use_structure = "unlevelled_cloud", True
                why = (
                    f"the structure and the ground agree ({sg:.2f}° apart) and are "
                    f"{s_ang:.2f}° off the input's vertical: the cloud is not levelled"
                )
            else:
                situation = "leaning_structure"
                why = (
                    f"the structure is {s_ang:.2f}° off the input's vertical and "
                    f"{sg:.2f}° off the ground"
                )
    if struct is not None and situation in ("level", "sloped_ground"):
        # within agree_deg of the input: not relevelled, but a frame the uprights say leans
        # past lean_deg against the input and the ground is a leaning frame
        s_ang = angle_deg(struct, axis)
        sg_ang = None if g is None else angle_deg(struct, g)
        if s_ang > prm.lean_deg and (sg_ang is None or sg_ang > prm.lean_deg):
            situation = "leaning_structure"
            why = f"the structure is {s_ang:.2f}° off the input's vertical" + (
                " (no ground seen)" if sg_ang is None else f" and {sg_ang:.2f}° off the ground"
            )
    if mode == "input":
        use_structure = False
    elif mode == "structure":
        use_structure = struct is not None
    vertical, reference = axis, "input"
    if use_structure and struct is not None:
        vertical, reference = struct, "structure"
        if g is not None and angle_deg(g, struct) <= prm.ground_refine_deg:
            vertical, reference = _up(g), "ground"
    why = f"{mode}: {why}; levelled on the {reference}'s vertical"
    if m.uprights is not None and m.decks is not None:
        ud = angle_deg(m.uprights, m.decks)
        if ud > prm.agree_deg:
            why += f" (the decks' normal is {ud:.2f}° off the uprights': not used)"
    rec = LevelRecord(
        mode=mode,
        reference=reference,
        situation=situation,
        why=why,
        uprights_deg=ang["uprights"],
        decks_deg=ang["decks"],
        ground_deg=ang["ground"],
        correction_deg=angle_deg(vertical, axis),
        n_upright_runs=m.n_runs,
    )
    return vertical, rec


def _structure(m: Measured) -> FloatArray | None:
    """The structure's vertical: the uprights' common direction (a line per upright, metres
    long: the finest estimate), else the decks' normal (``None``: neither measured).

    The decks do not overrule the uprights: seen from below, narrow decks give a biased
    normal, and a tilted platform is a finding of its own, not a frame.
    """
    return m.uprights if m.uprights is not None else m.decks
