"""A scaffold design from a DXF: the three views of a 2D drawing, or a 3D model.

2D drawings (docs/drawings.md): the views are found from their captions (``FRONT VIEW``,
``SIDE VIEW``, ``PLAN VIEW`` on layer ``TEXT``), or, without captions, from the layout (the view
above another with the same horizontal extent is the plan, the one beside it the side). Tubes
come from two-view matching: two projections of one tube share a coordinate (front and plan the
x, front and side the z, side and plan the y) at both ends; the candidate is checked in the
third view (its projection drawn there end to end, or, where it projects to a point, that point
on a drawn line), and what is still ambiguous is settled by the structure: uprights stand on
the ground and make the grid, every member ends at an upright node, guardrails (the members
above a lift level that carries no deck) run on the outer line and across the ends. Boards are
the boxes whose three projections are drawn on their layer, stairs the pitch lines of the front
view with their plan footprints and treads. Dimensions are read from their definition points.

The modules: :mod:`~scaffscan.drawing._dxf_entities` (the entities),
:mod:`~scaffscan.drawing._dxf_views` (finding and reading the views),
:mod:`~scaffscan.drawing._dxf_matching` (3D from the views), :mod:`~scaffscan.drawing._classify`
(tube kinds and ids, shared with the IFC reader); this one reads the file, its units and
dimensions, and drives them.

3D drawings: tubes are LINEs, boards 3DFACEs, flights inclined 3DFACEs on ``STAIR`` with their
treads as horizontal 3DFACEs.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from scaffscan._units import LENGTH_UNITS
from scaffscan.drawing._classify import tubes_to_components
from scaffscan.drawing._dxf_entities import BOARD_LAYERS, Entities, collect_entities
from scaffscan.drawing._dxf_matching import (
    boards_2d,
    check_explained,
    stairs_2d,
    structural_filter,
    tubes_2d,
)
from scaffscan.drawing._dxf_views import build_view, find_views
from scaffscan.drawing._model import (
    DesignResult,
    Problems,
    assemble_design,
    checked_file,
    to_design_frame,
)
from scaffscan.drawing._params import DxfParams
from scaffscan.drawing._three_view import VIEW_AXES
from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.model import TUBE_DIAMETER, Board, Component, ComponentKind, Stair
from scaffscan.typing import FloatArray

__all__ = ["DXF_UNITS", "read_2d_entities", "read_dxf_design"]

DXF_UNITS: Mapping[str, float] = MappingProxyType(
    {unit: {**LENGTH_UNITS, "dm": 0.1}[unit] for unit in ("mm", "cm", "dm", "m", "in", "ft")}
)
"""Drawing units a caller may name, metres per unit: the length units
(:data:`scaffscan._units.LENGTH_UNITS`) and the decimetre, which DXF's ``$INSUNITS`` also
knows; in the order the error message lists them (metric, then imperial)."""
_INSUNITS = {
    1: DXF_UNITS["in"],
    2: DXF_UNITS["ft"],
    4: DXF_UNITS["mm"],
    5: DXF_UNITS["cm"],
    6: DXF_UNITS["m"],
    14: DXF_UNITS["dm"],
}
"""Metres per unit by the DXF header's ``$INSUNITS`` code (the codes scaffscan reads)."""
_BOARD_THICKNESS = {
    ComponentKind.PLATFORM: 0.05,
    ComponentKind.TOE_BOARD: 0.03,
    ComponentKind.BASE_PLATE: 0.006,
}
"""A 3D model's boards are faces: their thickness by kind, metres."""
_NUMBER = re.compile(r"[-+]?\d+(?:[.,]\d+)?")
"""A dimension's number (a decimal point or comma)."""


def read_dxf_design(
    path: str | os.PathLike[str],
    *,
    units: str | float | None = None,
    recover: bool = False,
    params: DxfParams | None = None,
) -> DesignResult:
    """Read a scaffold design from a DXF drawing (three views, or a 3D model).

    Parameters
    ----------
    path : path-like
        The ``.dxf`` file.
    units : {"mm", "cm", "dm", "m", "in", "ft"} or float, optional
        The drawing unit (or metres per drawing unit) where the file's ``$INSUNITS`` is missing
        or 0; it overrides the file's own when given.
    recover : bool
        Keep going past what cannot be read (a corrupt section, a missing view, a dimension
        that disagrees with the geometry) and list it in ``problems``; by default the first
        problem is an :class:`~scaffscan.errors.InvalidInputError` naming the file.
    params : DxfParams, optional
        The reader's tolerances; the defaults by default.

    Returns
    -------
    DesignResult
        The design (``source`` ``"design"``, design frame, metres) and the problems.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scaffscan.synth import generate_scaffold, write_design_dxf
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "d.dxf"
    >>> write_design_dxf(generate_scaffold(n_bays=2, n_lifts=1, stair=False), p)
    >>> read_dxf_design(p).model.counts()["upright"]
    6
    """
    try:
        from ezdxf import recover as ezdxf_recover
        from ezdxf.filemanagement import readfile
        from ezdxf.lldxf.const import DXFError
    except ImportError as exc:  # pragma: no cover - ezdxf is a dependency
        raise MissingDependencyError("reading DXF needs ezdxf; pip install ezdxf") from exc
    params = DxfParams() if params is None else params
    label, p = checked_file(path)
    problems = Problems(label, recover)
    try:
        if recover:
            doc, auditor = ezdxf_recover.readfile(str(p))
            for err in auditor.errors:
                problems.add(f"DXF damage repaired: {err.message}")
            if not _ends_with_eof(p):
                problems.add(
                    "the file ends without its EOF marker; it is truncated, what it holds was read"
                )
        else:
            doc = readfile(str(p))
    except (OSError, UnicodeError, ValueError, DXFError) as exc:
        raise InvalidInputError(
            f"{label}: not a readable DXF file ({exc}); export it again, or read it "
            "with recover=True (--recover) to keep what can be read"
        ) from exc
    scale = _unit_scale(doc, units, label)
    ents = collect_entities(doc.modelspace(), scale)
    # a 3D model has faces or lines at different heights; a sheet lies in one plane (z = 0 or
    # any elevation)
    tube_z = np.array([seg[:, 2] for seg in ents.lines.get("TUBE", [])]).ravel()
    three_d = any(ents.faces.values()) or (len(tube_z) > 0 and float(np.ptp(tube_z)) > 1e-9)
    meta: dict[str, object] = {"source_file": label, "format": "dxf"}
    if three_d:
        comps = _read_3d(ents, problems, params)
        meta["dxf"] = "3d"
    else:
        comps = read_2d_entities(ents, problems, meta, params)
        meta["dxf"] = "2d"
    if not comps:
        raise InvalidInputError(
            f"{label}: no scaffold components found (no tubes on layer TUBE, no boards, no "
            "stairs); check the layer names (docs/drawings.md)"
        )
    comps = to_design_frame(comps)
    model = assemble_design(comps, metadata=meta)
    return DesignResult(model=model, problems=tuple(problems.items))


def _ends_with_eof(path: Path) -> bool:
    """Whether an ASCII DXF ends with its ``EOF`` marker (binary DXFs are not checked)."""
    with open(path, "rb") as fh:
        if fh.read(22).startswith(b"AutoCAD Binary DXF"):
            return True
        fh.seek(max(0, path.stat().st_size - 64))
        tail = fh.read().split()
    return bool(tail) and tail[-1].upper() == b"EOF"


def _unit_scale(doc: Any, units: str | float | None, label: str) -> float:
    """Metres per drawing unit: ``units`` where given (a name of :data:`DXF_UNITS` or metres
    per unit), else the file's ``$INSUNITS``."""
    if units is not None:
        if isinstance(units, str):
            key = units.strip().lower()
            if key not in DXF_UNITS:
                raise InvalidInputError(
                    f"units must be one of {', '.join(DXF_UNITS)} or metres per unit; got {units!r}"
                )
            return DXF_UNITS[key]
        value = float(units)
        if not np.isfinite(value) or value <= 0:
            raise InvalidInputError(f"units must be a positive number of metres; got {units!r}")
        return value
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code == 0:
        raise InvalidInputError(
            f"{label}: the DXF declares no drawing units ($INSUNITS missing or 0); pass units "
            "(e.g. units='mm', --units mm on the command line)"
        )
    if code not in _INSUNITS:
        raise InvalidInputError(
            f"{label}: unsupported drawing units $INSUNITS={code}; pass units (e.g. units='mm')"
        )
    return _INSUNITS[code]


def _read_3d(ents: Entities, problems: Problems, params: DxfParams) -> list[Component]:
    """A 3D model's components: tubes the LINEs on ``TUBE``, boards the 3DFACEs on their
    layers, flights the inclined 3DFACEs on ``STAIR`` with the treads above them."""
    tubes = [s for s in ents.lines.get("TUBE", []) if np.linalg.norm(s[1] - s[0]) > 1e-6]
    boards: list[tuple[ComponentKind, Board]] = []
    for layer, kind in BOARD_LAYERS.items():
        for face in ents.faces.get(layer, []):
            try:
                boards.append((kind, Board(face, thickness=_BOARD_THICKNESS[kind])))
            except InvalidInputError:
                problems.add(f"a degenerate 3DFACE on layer {layer} was skipped")
    flights: list[FloatArray] = []
    treads: list[FloatArray] = []
    for face in ents.faces.get("STAIR", []):
        dz = float(np.ptp(face[:, 2]))
        (flights if dz > params.flight_rise else treads).append(face)
    stairs = []
    for f in flights:
        st = _flight_from_face(f, treads, params.match_tol)
        if st is None:
            problems.add("a flight 3DFACE on layer STAIR has no treads; it was skipped")
        else:
            stairs.append(st)
    if not tubes:
        problems.add("no tubes (LINEs on layer TUBE) in the 3D model")
    return tubes_to_components(tubes, boards=boards, stairs=stairs)


def _flight_from_face(face: FloatArray, treads: list[FloatArray], tol: float) -> Stair | None:
    """A flight from its inclined footprint face (4, 3) and the tread faces above it (their
    centres inside its plan extent, ``tol`` metres, and between its foot and head)."""
    z = face[:, 2]
    order = np.argsort(z)
    low, high = face[order[:2]], face[order[2:]]
    # corners[0], [1] the foot, [3] above [0], [2] above [1]
    c0, c1 = low
    d0 = np.linalg.norm(high[:, :2] - c0[:2], axis=1)
    c3, c2 = (high[0], high[1]) if d0[0] < d0[1] else (high[1], high[0])
    zf, zh = float(c0[2]), float(c3[2])
    lo, hi = face[:, :2].min(axis=0) - tol, face[:, :2].max(axis=0) + tol
    n = 0
    for t in treads:
        ctr = t.mean(axis=0)
        if np.all(ctr[:2] > lo) and np.all(ctr[:2] < hi) and zf + tol < ctr[2] < zh - tol:
            n += 1
    if n == 0:
        return None
    run = float(np.linalg.norm(c3[:2] - c0[:2]))
    return Stair(
        np.stack([c0, c1, c2, c3]), n_steps=n, rise=(zh - zf) / (n + 1), going=run / (n + 1)
    )


def _dimension_scale(
    ents: Entities, problems: Problems, meta: dict[str, object], params: DxfParams
) -> float:
    """The factor from drawn to true lengths the dimensions state (1 for a drawing to scale):
    each DIMENSION's drawn length from its definition points, its value from its text where
    the text is a number, or plain LINE + TEXT pairs on ``DIM`` where exploded."""
    records: list[tuple[float, float | None]] = []
    for d in ents.dims:
        text = d["text"].replace("<>", "").strip()
        m = _NUMBER.search(text)
        records.append((d["drawn"], float(m.group().replace(",", ".")) if m else None))
    if not ents.dims:
        dim_lines = ents.lines.get("DIM", [])
        if dim_lines:
            segs = np.array([s[:, :2] for s in dim_lines])
            mids = segs.mean(axis=1)
            dirs = segs[:, 1] - segs[:, 0]
            lens = np.linalg.norm(dirs, axis=1)
            for layer, text, ins, rot in ents.texts:
                if layer != "DIM":
                    continue
                m = _NUMBER.fullmatch(text.strip())
                if not m:
                    continue
                u = np.array([np.cos(np.radians(rot)), np.sin(np.radians(rot))])
                along = np.abs(dirs @ u) > 0.99 * lens
                dist = np.linalg.norm(mids - ins[:2], axis=1)
                dist[~along] = np.inf
                k = int(np.argmin(dist))
                if np.isfinite(dist[k]):
                    records.append((float(lens[k]), float(m.group().replace(",", "."))))
    # values are in drawing units; drawn lengths are metres here
    valued = [(drawn, v * ents.unit) for drawn, v in records if v is not None and drawn > 0]
    meta["dimensions"] = [
        {"drawn": round(drawn, 6), "value": None if v is None else v * ents.unit}
        for drawn, v in records
    ]
    meta["dimension_scale"] = 1.0
    if not valued:
        return 1.0
    ratios = np.array([v / drawn for drawn, v in valued])
    scale = float(np.median(ratios))
    if abs(scale - 1.0) < params.unit_scale_snap:
        scale = 1.0
    for drawn, v in valued:
        if abs(v - scale * drawn) > max(params.dimension_abs, params.dimension_rel * v):
            problems.add(
                f"a dimension reads {v * 1000:.0f} mm but its definition points are "
                f"{drawn * 1000:.1f} mm apart; the dimension was ignored"
            )
    meta["dimension_scale"] = scale
    return scale


def read_2d_entities(
    ents: Entities, problems: Problems, meta: dict[str, object], params: DxfParams
) -> list[Component]:
    """A sheet's components: its views found and read, tubes matched across them, boards and
    stairs; every view line no tube explains a problem."""
    scale = _dimension_scale(ents, problems, meta, params)
    if scale != 1.0:  # a sheet drawn at a scale: work at full size from here on
        ents = Entities(
            lines={k: [v * scale for v in vs] for k, vs in ents.lines.items()},
            polys={k: [v * scale for v in vs] for k, vs in ents.polys.items()},
            texts=[(la, t, ins * scale, rot) for la, t, ins, rot in ents.texts],
            unit=ents.unit,
        )
    found = find_views(ents, problems, params)
    lost = {
        "front": "ledgers, guardrails, braces, toe-boards along the façade and stairs",
        "plan": "ledgers, transoms, guardrails, braces, rakers, platforms and stairs",
        "side": "uprights, transoms, end guardrails and rakers",
    }
    for v in VIEW_AXES:
        if v not in found:
            problems.add(f"no {v.upper()} VIEW found; its {lost[v]} could not be read")
    if len(found) < 2:
        raise InvalidInputError(
            f"{problems.label}: only one view ({', '.join(found)}) recognised; a design needs "
            "at least two of FRONT VIEW, PLAN VIEW and SIDE VIEW"
        )
    views = {
        name: build_view(ents, keys, problems, name, params)[0] for name, (_, keys) in found.items()
    }
    meta["views"] = sorted(views)
    boards = boards_2d(views, None, params)
    decks = [float(b.corners[:, 2].max()) for k, b in boards if k is ComponentKind.PLATFORM]
    segs = structural_filter(tubes_2d(views, params), decks, params)
    vertical = np.abs(segs[:, 1, 2] - segs[:, 0, 2]) > params.vertical_cos * np.linalg.norm(
        segs[:, 1] - segs[:, 0], axis=1
    )
    if vertical.any():
        boards = boards_2d(views, segs[vertical].mean(axis=(0, 1))[:2], params)
    diam = (
        float(np.median(np.concatenate([v.diam for v in views.values()])))
        if len(segs)
        else TUBE_DIAMETER
    )
    stairs = stairs_2d(views, problems, params)
    check_explained(views, segs, problems, params)
    return tubes_to_components(
        list(segs), diameters=[diam] * len(segs), boards=boards, stairs=stairs
    )
