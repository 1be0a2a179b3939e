"""The drawing readers' parameter objects and the design-reader registry: the defaults are the
readers' own, a changed field changes what is read, and the registry dispatches by suffix."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from scaffscan.drawing import (
    DESIGN_READERS,
    RASTER_SUFFIXES,
    DxfParams,
    RasterParams,
    read_design_file,
    read_dxf_design,
    read_raster_design,
)
from scaffscan.drawing._raster_masks import sheet_masks
from scaffscan.errors import InvalidInputError
from scaffscan.model import component_to_dict
from scaffscan.synth import generate_scaffold, render_sheet, write_design_dxf, write_sheet


def _components(result):
    return [component_to_dict(c) for c in result.model]


@pytest.fixture(scope="module")
def small():
    return generate_scaffold(n_bays=1, n_lifts=1, stair=False, rng=2)


@pytest.mark.parametrize("cls", [DxfParams, RasterParams])
def test_params_are_frozen_and_every_field_documented(cls):
    params = cls()
    field = dataclasses.fields(cls)[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(params, field.name, getattr(params, field.name))
    lines = inspect.getsource(cls).splitlines()
    names = [f.name for f in dataclasses.fields(cls)]
    assert len(names) >= 20
    for name in names:  # a field's line is followed by its docstring
        k = next(i for i, ln in enumerate(lines) if ln.strip().startswith(f"{name}:"))
        assert lines[k + 1].strip().startswith('"""'), name


def test_dxf_defaults_are_the_readers_and_a_wide_view_gap_merges_the_views(small, tmp_path):
    path = tmp_path / "d.dxf"
    write_design_dxf(small, path)
    plain = read_dxf_design(path)
    assert _components(read_dxf_design(path, params=DxfParams())) == _components(plain)
    assert plain.model.counts()["upright"] == 4
    # empty space wider than the sheet separates nothing: one view, no design
    with pytest.raises(InvalidInputError, match="VIEW"):
        read_dxf_design(path, params=DxfParams(view_gap=100.0))


def test_a_colour_sheet_is_monochrome_to_a_colour_fraction_it_cannot_reach(small):
    img = render_sheet(small).image
    assert sheet_masks(img).colour
    assert sheet_masks(img, RasterParams()).colour
    assert not sheet_masks(img, RasterParams(colour_fraction=1e9)).colour


def test_raster_defaults_are_the_readers_and_no_ring_means_no_upright(small, tmp_path):
    (path,) = write_sheet(render_sheet(small), tmp_path / "s.png")
    plain = read_raster_design(path)
    assert _components(read_raster_design(path, params=RasterParams())) == _components(plain)
    assert len(plain.model.of_kind("upright")) == 4
    # a ring ratio above any drawn ring's: no tube is seen end on, no upright stands
    none = read_raster_design(path, params=RasterParams(ring_min=10.0), recover=True)
    assert len(none.model.of_kind("upright")) == 0


def test_the_registry_dispatches_by_suffix(small, tmp_path):
    assert set(DESIGN_READERS) == {".dxf", ".ifc", ".pdf"}
    assert ".png" in RASTER_SUFFIXES
    assert ".jpg" in RASTER_SUFFIXES
    dxf = tmp_path / "d.dxf"
    write_design_dxf(small, dxf)
    assert _components(read_design_file(dxf)) == _components(read_dxf_design(dxf))
    other = tmp_path / "d.step"
    other.write_text("ISO-10303-21;")
    with pytest.raises(InvalidInputError, match=r"unknown design format \.step"):
        read_design_file(other)
    images = []
    for k in range(4):
        images.append(tmp_path / f"v{k}.png")
        images[-1].write_bytes(b"png")
    with pytest.raises(InvalidInputError, match="4 images given"):
        read_design_file(images)
    with pytest.raises(InvalidInputError, match="no design given"):
        read_design_file([])


def test_more_readers_join_the_registry(small, tmp_path):
    path = tmp_path / "d.json"
    path.write_text("{}")
    seen = []

    def reader(p, *, units, recover):
        seen.append((str(p), units, recover))
        return read_dxf_design(dxf)

    dxf = tmp_path / "d.dxf"
    write_design_dxf(small, dxf)
    result = read_design_file(path, units="mm", recover=True, readers={".json": reader})
    assert seen == [(str(path), "mm", True)]
    assert _components(result) == _components(read_dxf_design(dxf))
