"""JSON (de)serialisation of models and findings in the ``scaffscan.report/1`` schema.

Coordinates are metres in the frame of the input cloud. The schema itself ships as
``scaffscan/schemas/report.schema.json``; :func:`report_schema` loads it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from scaffscan._version import __version__
from scaffscan.errors import InvalidInputError
from scaffscan.model._component import Board, Component, ComponentKind, Stair, Tube
from scaffscan.model._finding import Finding
from scaffscan.model._scaffold import Bay, Lift, ModelSource, ScaffoldModel

__all__ = [
    "SCHEMA_ID",
    "InputInfo",
    "Report",
    "component_from_dict",
    "component_to_dict",
    "finding_from_dict",
    "finding_to_dict",
    "report_schema",
]

SCHEMA_ID = "scaffscan.report/1"


def _pt(a: Any) -> list[float]:
    return [float(v) for v in np.asarray(a, dtype=np.float64).ravel()]


def _pts(a: Any) -> list[list[float]]:
    return [_pt(r) for r in np.asarray(a, dtype=np.float64)]


def _board_dict(b: Board) -> dict[str, Any]:
    return {"corners": _pts(b.corners), "thickness": b.thickness}


def component_to_dict(c: Component) -> dict[str, Any]:
    """One component as a JSON-ready dict."""
    d: dict[str, Any] = {
        "id": c.id,
        "kind": c.kind.value,
        "n_points": c.n_points,
        "confidence": c.confidence,
        "bay": c.bay,
        "lift": c.lift,
    }
    s = c.shape
    if isinstance(s, Tube):
        d.update(
            axis=_pts(s.axis),
            diameter=s.diameter,
            length=s.length,
            tilt_deg=s.tilt_deg,
            straightness=s.straightness,
        )
    elif isinstance(s, Board):
        d.update(_board_dict(s), length=s.length, width=s.width, tilt_deg=s.tilt_deg)
        if s.planks:
            d["planks"] = [_board_dict(p) for p in s.planks]
    else:
        d.update(
            corners=_pts(s.corners),
            n_steps=s.n_steps,
            rise=s.rise,
            going=s.going,
            direction=_pt(s.direction),
        )
    d["attrs"] = dict(c.attrs)
    if c.scaffold is not None:
        d["scaffold"] = c.scaffold
    return d


def component_from_dict(d: Mapping[str, Any]) -> Component:
    """Inverse of :func:`component_to_dict` (derived values such as ``length`` are recomputed)."""
    kind = ComponentKind(d["kind"])
    shape: Tube | Board | Stair
    if "axis" in d:
        (s, e) = d["axis"]
        shape = Tube(start=s, end=e, diameter=d["diameter"], straightness=d.get("straightness"))
    elif kind is ComponentKind.STAIR:
        shape = Stair(corners=d["corners"], n_steps=d["n_steps"], rise=d["rise"], going=d["going"])
    else:
        planks = tuple(
            Board(corners=p["corners"], thickness=p["thickness"]) for p in d.get("planks", ())
        )
        shape = Board(corners=d["corners"], thickness=d["thickness"], planks=planks)
    return Component(
        id=d["id"],
        kind=kind,
        shape=shape,
        n_points=d.get("n_points", 0),
        confidence=d.get("confidence", 1.0),
        bay=d.get("bay"),
        lift=d.get("lift"),
        attrs=d.get("attrs", {}),
        scaffold=d.get("scaffold"),
    )


def _bay_to_dict(b: Bay) -> dict[str, Any]:
    return {
        "id": b.id,
        **({"scaffold": b.scaffold} if b.scaffold is not None else {}),
        "corners": _pts(b.corners),
        "uprights": list(b.uprights),
        "stair": b.stair,
        "length": b.length,
        "width": b.width,
        "lifts": [
            {"lift": lf.lift, "z": lf.z, "platform": lf.platform, "coverage": dict(lf.coverage)}
            for lf in b.lifts
        ],
    }


def _bay_from_dict(d: Mapping[str, Any]) -> Bay:
    return Bay(
        id=d["id"],
        corners=d["corners"],
        lifts=tuple(
            Lift(
                lift=x["lift"], z=x["z"], platform=x.get("platform"), coverage=x.get("coverage", {})
            )
            for x in d["lifts"]
        ),
        uprights=tuple(d.get("uprights", ())),
        stair=d.get("stair"),
        scaffold=d.get("scaffold"),
    )


def finding_to_dict(f: Finding) -> dict[str, Any]:
    return {
        "rule": f.rule,
        "defect": f.defect,
        "severity": f.severity.value,
        "location": _pt(f.location),
        "bay": f.bay,
        "bays": list(f.bays),
        "lift": f.lift,
        "components": list(f.components),
        "measured": f.measured,
        "limit": f.limit,
        "unit": f.unit,
        "clause": f.clause,
        "message": f.message,
    }


def finding_from_dict(d: Mapping[str, Any]) -> Finding:
    return Finding(
        rule=d["rule"],
        defect=d["defect"],
        severity=d["severity"],
        location=d["location"],
        message=d["message"],
        bay=d.get("bay"),
        bays=tuple(d.get("bays", ())),
        lift=d.get("lift"),
        components=tuple(d.get("components", ())),
        measured=d.get("measured"),
        limit=d.get("limit"),
        unit=d.get("unit"),
        clause=d.get("clause"),
    )


@dataclass(frozen=True)
class InputInfo:
    """What was read: ``path`` as given, ``format`` (e.g. ``"las"``), ``n_points``."""

    path: str
    format: str
    n_points: int


@dataclass(frozen=True)
class Report:
    """An inspection report: the model, its findings and where the input came from.

    ``to_dict`` gives the ``scaffscan.report/1`` document; ``from_dict`` reads one back.
    """

    model: ScaffoldModel
    findings: tuple[Finding, ...] = ()
    input: InputInfo | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        m = self.model
        doc: dict[str, Any] = {
            "schema": SCHEMA_ID,
            "generator": {"name": "scaffscan", "version": __version__},
            "units": "m",
            "source": m.source.value,
            "input": None
            if self.input is None
            else {
                "path": self.input.path,
                "format": self.input.format,
                "n_points": self.input.n_points,
            },
            "components": [component_to_dict(c) for c in m.components],
            "bays": [_bay_to_dict(b) for b in m.bays],
            "findings": [finding_to_dict(f) for f in self.findings],
            "metadata": dict(m.metadata),
        }
        doc.update(self.extra)
        return doc

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> Report:
        """Read a document; raises :class:`InvalidInputError` if its schema id is not ours."""
        if doc.get("schema") != SCHEMA_ID:
            raise InvalidInputError(
                f"expected a {SCHEMA_ID!r} document; got schema {doc.get('schema')!r}"
            )
        model = ScaffoldModel(
            components=tuple(component_from_dict(c) for c in doc["components"]),
            bays=tuple(_bay_from_dict(b) for b in doc["bays"]),
            source=ModelSource(doc.get("source", "as_built")),
            metadata=doc.get("metadata", {}),
        )
        inp = doc.get("input")
        known = {
            "schema",
            "generator",
            "units",
            "source",
            "input",
            "components",
            "bays",
            "findings",
            "metadata",
        }
        return cls(
            model=model,
            findings=tuple(finding_from_dict(f) for f in doc.get("findings", ())),
            input=None if inp is None else InputInfo(inp["path"], inp["format"], inp["n_points"]),
            extra={k: v for k, v in doc.items() if k not in known},
        )


def report_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``scaffscan.report/1`` documents."""
    text = resources.files("scaffscan").joinpath("schemas/report.schema.json").read_text("utf-8")
    schema: dict[str, Any] = json.loads(text)
    return schema
