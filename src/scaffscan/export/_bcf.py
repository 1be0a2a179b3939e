"""BCF 3.0 (buildingSMART's BIM Collaboration Format): one topic per finding, to load beside
the IFC file.

A zip of small XML files written with the standard library (the maintained BCF library is
GPL-3.0): ``bcf.version``, ``extensions.xml`` and, per topic, ``<guid>/markup.bcf`` (title,
priority = severity, labels = defect and clause, description = message with measured value and
limit) and ``<guid>/viewpoint.bcfv`` (a perspective camera 4 m from the finding's place,
looking at it, z up; the IFC GUIDs of the components the finding names, selected). Topic and
viewpoint GUIDs are stable for a report, so a re-export updates the same topics (pass ``when``
for the same bytes too).
"""

from __future__ import annotations

import os
import uuid
import xml.etree.ElementTree as ET
import zipfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from scaffscan.export._common import ExportScene, scene_of
from scaffscan.model import Finding, Report
from scaffscan.report import atomic_output
from scaffscan.typing import FloatArray

__all__ = ["topic_guids", "write_bcf"]

_NS = uuid.UUID("4d1f6a52-6c2e-4b8e-9a51-5ca1f5ca0002")
_VIEW_DIR = np.array([-0.5, 0.7, -0.5])  # looking in, along the façade's normal and down


def _text(parent: ET.Element, tag: str, text: str) -> ET.Element:
    e = ET.SubElement(parent, tag)
    e.text = text
    return e


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    data: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return data


def _describe(f: Finding) -> str:
    parts = [f.message]
    if f.measured is not None:
        unit = f" {f.unit}" if f.unit else ""
        limit = "" if f.limit is None else f", limit {f.limit:.4g}{unit}"
        parts.append(f"measured {f.measured:.4g}{unit}{limit}")
    if f.clause:
        parts.append(f"clause: {f.clause}")
    return "; ".join(parts)


def _markup(f: Finding, topic: str, view: str, when: str) -> bytes:
    root = ET.Element("Markup")
    t = ET.SubElement(root, "Topic", Guid=topic, TopicType="Issue", TopicStatus="Open")
    where = f" (bay {f.bay}{'' if f.lift is None else f' lift {f.lift}'})" if f.bay else ""
    _text(t, "Title", f"{f.defect}{where}"[:250])
    _text(t, "Priority", f.severity.value)
    labels = ET.SubElement(t, "Labels")
    for label in (f.defect, f.rule, f.clause):
        if label:
            _text(labels, "Label", label)
    _text(t, "CreationDate", when)
    _text(t, "CreationAuthor", "scaffscan")
    _text(t, "Description", _describe(f))
    vps = ET.SubElement(t, "Viewpoints")
    vp = ET.SubElement(vps, "ViewPoint", Guid=view)
    _text(vp, "Viewpoint", "viewpoint.bcfv")
    return _xml(root)


def _point(parent: ET.Element, tag: str, v: FloatArray) -> None:
    e = ET.SubElement(parent, tag)
    for axis, x in zip("XYZ", v, strict=True):
        _text(e, axis, repr(float(x)))


def _viewpoint(f: Finding, view: str, scene: ExportScene) -> bytes:
    root = ET.Element("VisualizationInfo", Guid=view)
    ids = {c.id: g for c, g in zip(scene.model.components, scene.guids, strict=True)}
    comps = ET.SubElement(root, "Components")
    sel = ET.SubElement(comps, "Selection")
    for cid in f.components:
        if cid in ids:
            ET.SubElement(sel, "Component", IfcGuid=ids[cid])
    ET.SubElement(comps, "Visibility", DefaultVisibility="true")
    d = _VIEW_DIR / np.linalg.norm(_VIEW_DIR)
    up = np.array([0.0, 0.0, 1.0])
    up = up - d * float(up @ d)
    up /= np.linalg.norm(up)
    cam = ET.SubElement(root, "PerspectiveCamera")
    _point(cam, "CameraViewPoint", np.asarray(f.location) - 4.0 * d)
    _point(cam, "CameraDirection", d)
    _point(cam, "CameraUpVector", up)
    _text(cam, "FieldOfView", "60.0")
    _text(cam, "AspectRatio", "1.5")
    return _xml(root)


def _extensions(report: Report) -> bytes:
    root = ET.Element("Extensions")
    tt = ET.SubElement(root, "TopicTypes")
    _text(tt, "TopicType", "Issue")
    ts = ET.SubElement(root, "TopicStatuses")
    _text(ts, "TopicStatus", "Open")
    pr = ET.SubElement(root, "Priorities")
    for s in ("critical", "major", "minor", "info"):
        _text(pr, "Priority", s)
    labels = sorted({x for f in report.findings for x in (f.defect, f.rule, f.clause) if x})
    if labels:
        tl = ET.SubElement(root, "TopicLabels")
        for label in labels:
            _text(tl, "TopicLabel", label)
    return _xml(root)


def topic_guids(report: Report) -> list[tuple[str, str]]:
    """The (topic, viewpoint) GUIDs of each finding, stable for a report."""
    key = "" if report.input is None else report.input.path
    out = []
    for i, f in enumerate(report.findings):
        seed = f"{key}\n{i}\n{f.rule}\n{f.bay}\n{f.lift}"
        out.append((str(uuid.uuid5(_NS, seed + "\ntopic")), str(uuid.uuid5(_NS, seed + "\nview"))))
    return out


def write_bcf(
    report: Report, path: str | os.PathLike[str], *, when: datetime | None = None
) -> Path:
    """Write one BCF 3.0 topic per finding of ``report`` to ``path`` (a ``.bcf`` zip)."""
    scene = scene_of(report)
    stamp = (when or datetime.now(UTC)).astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    target = Path(path)
    with atomic_output(target) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("bcf.version", _xml(ET.Element("Version", VersionId="3.0")))
        z.writestr("extensions.xml", _extensions(report))
        for f, (topic, view) in zip(report.findings, topic_guids(report), strict=True):
            z.writestr(f"{topic}/markup.bcf", _markup(f, topic, view, stamp))
            z.writestr(f"{topic}/viewpoint.bcfv", _viewpoint(f, view, scene))
    return target
