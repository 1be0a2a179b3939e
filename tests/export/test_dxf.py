"""3D DXF reads back with ezdxf: a layer per kind, the same components (ids in XDATA), tube
axes and board corners within 1 mm, metres."""

import numpy as np
import pytest

from scaffscan.export import APP_ID, layer_of, write_dxf
from scaffscan.model import Board, Tube


@pytest.fixture(scope="module")
def dxf(scene, tmp_path_factory):
    import ezdxf

    return ezdxf.readfile(str(write_dxf(scene.report, tmp_path_factory.mktemp("dxf") / "r.dxf")))


def _entities(doc):
    out = {}
    for e in doc.modelspace():
        if e.dxf.layer == "SCAFF_FINDING":
            continue
        tags = e.get_xdata(APP_ID)
        out[tags[0].value] = e
    return out


def test_units_and_layers(dxf, scene):
    assert dxf.header["$INSUNITS"] == 6
    for c in scene.report.model.components:
        assert layer_of(c.kind) in dxf.layers


def test_every_component_on_its_layer_within_a_millimetre(dxf, scene):
    ents = _entities(dxf)
    model = scene.report.model
    assert set(ents) == {c.id for c in model.components}
    for c in model.components:
        e = ents[c.id]
        assert e.dxf.layer == layer_of(c.kind)
        s = c.shape
        if isinstance(s, Tube):
            assert e.dxftype() == "LINE"
            got = np.array([list(e.dxf.start), list(e.dxf.end)])
            assert np.abs(got - s.axis).max() < 1e-3
        elif isinstance(s, Board):
            assert e.dxftype() == "3DFACE"
            got = np.array([list(v) for v in e.wcs_vertices()])
            assert np.abs(got - s.corners).max() < 1e-3
        else:
            assert e.dxftype() == "MESH"
            v = np.array([list(p) for p in e.vertices])
            assert np.all(v[:, :2].min(axis=0) <= s.corners[:, :2].min(axis=0) + 1e-3)


def test_places_without_a_component_are_points(dxf, scene):
    pts = [e for e in dxf.modelspace() if e.dxf.layer == "SCAFF_FINDING"]
    # the finding with no component and the missing guardrail of the compliance check
    assert len(pts) == 2
    got = np.array([list(e.dxf.location) for e in pts])
    want = scene.report.findings[1].location
    assert np.linalg.norm(got - want, axis=1).min() < 1e-3
