"""The rules over an inspection's as-built model: in one frame, or run by run where the
scaffold has several runs (each in its own frame, the other runs' bays closing its ends at a
corner); the findings in the input frame, the pack and tolerances used and each bay's status."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from scaffscan.detect._runs import Run
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    Finding,
    ScaffoldModel,
)
from scaffscan.rules import RulePack, check_rules
from scaffscan.typing import FloatArray


def _check_safety(
    local: ScaffoldModel,
    pack: RulePack,
    ground_z: float,
    to_input: RigidTransform,
    wall_y: float | None,
    tube_rms: FloatArray,
    runs: Sequence[Run] = (),
    vertical: FloatArray | None = None,
    *,
    unmodelled: FloatArray,
) -> tuple[tuple[Finding, ...], dict[str, Any], dict[str, Any]]:
    """The rules over the as-built model: its findings in the input frame, the pack and the
    tolerances used (the report's ``rules``) and each bay's status (its ``status``). A model
    of several ``runs`` is checked run by run, each in its own frame (its outer side, its
    wall, its real ends: the bays of the other runs close an end at a corner). ``vertical``
    (3,): gravity in the model's frame (default its z). ``unmodelled`` (m, 2): the plan
    positions of uprights seen outside every bay, in the levelled frame (an open side they
    stand beyond is not judged missing anything)."""
    # a value within the measurement's reach of its limit is not reported: twice the
    # scan's noise (the tubes' median fit residual), at least 1 cm and 0.3 degrees
    noise = float(np.median(tube_rms)) if len(tube_rms) else 0.0
    length_tol = max(0.01, 2.0 * noise)
    angle_tol = 0.3 + float(np.degrees(np.arctan(noise / 2.0)))
    if len(runs) > 1:
        findings, status = _check_runs(
            local,
            pack,
            ground_z,
            to_input,
            runs,
            length_tol,
            angle_tol,
            vertical,
            unmodelled=unmodelled,
        )
    else:
        checked = check_rules(
            local,
            pack,
            wall=wall_y,
            ground_z=ground_z,
            length_tolerance=length_tol,
            angle_tolerance_deg=angle_tol,
            vertical=vertical,
            unmodelled=unmodelled,
        )
        findings = tuple(
            replace(f, location=to_input.apply(f.location[None, :])[0]) for f in checked.findings
        )
        status = checked.status_dict()
    used = pack.to_dict()
    used["tolerance"] = {
        "noise": round(noise, 5),
        "length": round(length_tol, 5),
        "angle_deg": round(angle_tol, 4),
    }
    return findings, used, status


def _check_runs(
    local: ScaffoldModel,
    pack: RulePack,
    ground_z: float,
    to_input: RigidTransform,
    runs: Sequence[Run],
    length_tol: float,
    angle_tol: float,
    vertical: FloatArray | None = None,
    *,
    unmodelled: FloatArray,
) -> tuple[tuple[Finding, ...], dict[str, Any]]:
    """The rules run by run: each run's bays and components (and the corner standards its bays
    share with another run) in its own frame, the other runs' bays closing its ends at a
    corner, the uprights seen outside every bay (``unmodelled``, (m, 2) in the levelled
    frame) carried into it; the findings in the input frame and the merged status."""
    by_run: dict[str, list[str]] = local.metadata.get("runs", {})
    findings: list[Finding] = []
    summary: dict[str, int] = {}
    judged = {"bays": 0, "judged": 0, "not_judged": 0, "not_judged_bays": []}
    bays_status: list[dict[str, Any]] = []
    for run in runs:
        ids = set(by_run.get(str(run.id), []))
        mine = [b for b in local.bays if b.id in ids]
        ups = {u for b in mine for u in b.uprights}
        comps = [c for c in local.components if c.attrs.get("run") == run.id or c.id in ups]
        sub = replace(local, components=tuple(comps), bays=tuple(mine)).transformed(run.to_run)
        others = [b.transformed(run.to_run) for b in local.bays if b.id not in ids]
        checked = check_rules(
            sub,
            pack,
            wall=run.wall,
            ground_z=ground_z,
            length_tolerance=length_tol,
            angle_tolerance_deg=angle_tol,
            neighbours=others,
            vertical=None if vertical is None else run.to_run.rotation @ vertical,
            unmodelled=run.to_run.apply(np.c_[unmodelled, np.zeros(len(unmodelled))])[:, :2],
        )
        back = to_input @ run.to_run.inverse()
        findings += [
            replace(f, location=back.apply(f.location[None, :])[0]) for f in checked.findings
        ]
        st = checked.status_dict()
        for k, v in st["summary"].items():
            summary[k] = summary.get(k, 0) + int(v)
        for k in ("bays", "judged", "not_judged"):
            judged[k] += st["judged"][k]
        judged["not_judged_bays"] += st["judged"]["not_judged_bays"]
        bays_status += st["bays"]
    return _whole_once(findings, len(runs)), {
        "summary": summary,
        "judged": judged,
        "bays": bays_status,
    }


def _whole_once(findings: list[Finding], n_runs: int) -> tuple[Finding, ...]:
    """The findings of several runs with a finding on the whole scaffold (no bay) kept once;
    ``no_access`` to a lift only where no run has a stair to it (the runs are joined at their
    corners: one stair serves them all)."""
    seen: dict[tuple[str, str, int | None], int] = {}
    for f in findings:
        if f.bay is None and not f.bays:
            key = (f.rule, f.defect, f.lift)
            seen[key] = seen.get(key, 0) + 1
    out: list[Finding] = []
    kept: set[tuple[str, str, int | None]] = set()
    for f in findings:
        if f.bay is not None or f.bays:
            out.append(f)
            continue
        key = (f.rule, f.defect, f.lift)
        if key in kept or (f.defect == "no_access" and seen[key] < n_runs):
            continue
        kept.add(key)
        out.append(f)
    return tuple(out)
