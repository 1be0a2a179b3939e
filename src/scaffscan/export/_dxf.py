"""3D DXF through ezdxf: one layer per kind (``SCAFF_UPRIGHT``, ``SCAFF_PLATFORM``, ...).

Tubes are ``LINE`` entities along their axis (start to end, metres, input frame, float64);
boards are ``3DFACE`` entities of their top face corners; stairs are ``MESH`` entities of their
treads and stringers. Every entity carries XDATA under the application ``SCAFFSCAN``: the
component id, its status and the tube's diameter or the board's thickness. Places of findings
that name no component are ``POINT`` entities on ``SCAFF_FINDING``. Units: metres (``$INSUNITS`` 6).
"""

from __future__ import annotations

import os
from pathlib import Path

from scaffscan.export._common import component_mesh, scene_of
from scaffscan.model import Board, ComponentKind, Report, Tube
from scaffscan.report import atomic_output, places

__all__ = ["APP_ID", "layer_of", "write_dxf"]

APP_ID = "SCAFFSCAN"
_STATUS_COLOUR = {"ok": 3, "finding": 30, "missing": 1, "not_observed": 6}  # ACI colours


def layer_of(kind: ComponentKind | str) -> str:
    """The DXF layer of a component kind: ``SCAFF_`` and the kind in capitals."""
    return f"SCAFF_{ComponentKind(kind).value.upper()}"


def write_dxf(report: Report, path: str | os.PathLike[str]) -> Path:
    """Write ``report``'s as-built model as a 3D DXF (R2018) to ``path``, atomically."""
    import ezdxf
    from ezdxf.entities.dxfgfx import DXFGraphic

    scene = scene_of(report)
    doc = ezdxf.new("R2018")  # type: ignore[attr-defined]
    doc.header["$INSUNITS"] = 6
    doc.appids.add(APP_ID)
    msp = doc.modelspace()
    for kind in ComponentKind:
        doc.layers.add(layer_of(kind))
    doc.layers.add("SCAFF_FINDING", color=1)
    for i, (c, status) in enumerate(zip(scene.model.components, scene.statuses, strict=True)):
        attribs = {"layer": layer_of(c.kind), "color": _STATUS_COLOUR.get(status, 7)}
        s = c.shape
        xdata: list[tuple[int, str | float]] = [(1000, c.id), (1000, status)]
        e: DXFGraphic
        if isinstance(s, Tube):
            e = msp.add_line(tuple(s.start), tuple(s.end), dxfattribs=attribs)
            xdata.append((1040, float(s.diameter)))
        elif isinstance(s, Board):
            e = msp.add_3dface([tuple(p) for p in s.corners], dxfattribs=attribs)
            xdata.append((1040, float(s.thickness)))
        else:
            v, t = component_mesh(scene, i)
            mesh = msp.add_mesh(dxfattribs=attribs)
            e = mesh
            with mesh.edit_data() as data:
                data.vertices = [tuple(p) for p in v]
                data.faces = [tuple(int(i) for i in f) for f in t]
        e.set_xdata(APP_ID, xdata)
    for p in places(report):
        if p.components:
            continue
        pt = msp.add_point(tuple(p.location), dxfattribs={"layer": "SCAFF_FINDING"})
        pt.set_xdata(APP_ID, [(1000, p.key), (1000, p.status), (1000, p.title[:250])])
    target = Path(path)
    with atomic_output(target) as tmp:
        doc.saveas(tmp)
    return target
