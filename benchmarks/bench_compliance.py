"""Benchmark: design compliance on simulated sites erected with known differences.

For each site of ``benchmarks/compliance_sites.py``: generate the design (the clean model),
erect it with the site's changes (``inject_defect``), build the site, scan it (TLS or SLAM),
place the scan (yaw, site grid, tilt), write the design as design.json, DXF and/or a rendered
sheet, and run ``scaffscan.pipeline.inspect(cloud, design=path, rules=None)`` for each; then
score ``report.extra["compliance"]`` against what was changed (the targets). TLS runs are also
checked with the simulator's stations given (``stations=``, placed as the scan is, as
``scaffscan inspect --stations`` takes them), scored the same way, as figures:

- **alignment**: the reported design -> input transform against the true one (the placement,
  after the design origin ``scaffscan.drawing.design_origin`` for drawings and DXF): the largest
  displacement of the design's bounding-box corners (m) and the rotation angle between the two
  (deg); target <= 1 cm and <= 0.1 deg on TLS;
- **changes**: each removed component (``missing_*``) must be ``missing`` (and is counted when
  reported ``present``, target 0); a stair with a step more or fewer must be ``deviates`` with
  ``steps`` exceeded, a moved upright ``deviates`` with ``position``, a longer bay's ledgers
  ``deviates`` with ``length``; the study's 7-versus-8 steps case must be reported; a changed
  component the scan did not show (fewer than ``MIN_POINTS`` = 20 of its points, as
  bench_inspect leaves unobservable truth out: a longer bay's ledger under its deck) may be
  ``not_observed`` instead, and their number is a figure; likewise a removed component whose
  place the scan could not have shown: where one was not reported ``missing``, the design as
  drawn is scanned from the same stations, and under ``MIN_POINTS`` of its points on it there
  (c-3x2-tls T9: 4, at the stair's head under the deck's end) its absence cannot be shown
  either; it may be ``not_observed`` (never ``present``) and is counted apart, in a figure;
- **hidden bay**: the components of a sheeted bay (seen by no station) must be ``not_observed``,
  none ``missing``, none ``present``;
- **false verdicts** on components the changes did not touch (same geometry in the design and
  the erected scaffold, not in a sheeted bay): ``missing`` and ``deviates`` counted and listed,
  and every ``extra`` (no target; they matter);
- **bad designs**: another scaffold's design must raise ``DesignMismatchError``; the design in
  millimetres must raise it and name the units; a mirrored design must be aligned with
  ``mirrored`` set;
- **speed**: the big site (at least 10M TLS points, a design of at least 300 components):
  inspect wall time,
  target <= 90 s (skipped by ``--quick``).

Design ids: a design.json keeps the clean model's ids; for DXF and sheets the read design is
matched to the clean model in the design frame (``scaffscan.model.match_components``) to
translate its ids.

Writes ``benchmarks/results/bench_compliance.json`` and ``.md`` (``_quick`` with ``--quick`` or
``--sites``) and prints one line per run and one summary line. Exit code 0 when every target is
met, 1 otherwise.

    python benchmarks/bench_compliance.py [--quick] [--sites NAME,...] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
import traceback
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import command_line, json_default, report_header, src_state
from compliance_sites import BY_NAME, SITES, ComplianceSite, describe

RESULTS = Path(__file__).resolve().parent / "results"

ALIGN_TARGET_M = 0.01
ALIGN_TARGET_DEG = 0.1
BIG_TARGET_S = 90.0
MIN_POINTS = 20
"""A changed component with fewer scan points than this was not shown by the scan (as
bench_inspect's ``--min-points``): ``not_observed`` is a right verdict for it."""
REMOVED = (
    "missing_member",
    "missing_platform",
    "missing_toe_board",
    "missing_guardrail",
    "missing_brace",
)
"""Changes that remove components (expected ``missing``)."""
DEVIATION_KEY = {
    "extra_stair_step": "steps",
    "missing_stair_step": "steps",
    "moved_upright": "position",
    "oversized_bay": "length",
}
"""Changes that alter a component -> the deviation key it must exceed."""
GEOMETRY_ATOL = 1e-6
"""Two components are the same when their geometry agrees within this, metres."""


# ---------------------------------------------------------------- truth of a site (pure)


def _geometry(c: Any) -> np.ndarray:
    s = c.shape
    if hasattr(s, "axis"):
        return np.asarray(s.axis, dtype=np.float64)
    pts = np.asarray(s.corners, dtype=np.float64)
    if hasattr(s, "n_steps"):
        return np.vstack([pts, [[s.n_steps, 0.0, 0.0]]])
    return pts


def touched(clean: Any, erected: Any) -> set[str]:
    """Clean-model ids that the changes removed or whose geometry they changed."""
    out = set()
    for c in clean.components:
        if c.id not in erected:
            out.add(c.id)
            continue
        a, b = _geometry(c), _geometry(erected[c.id])
        if a.shape != b.shape or not np.allclose(a, b, atol=GEOMETRY_ATOL, rtol=0.0):
            out.add(c.id)
    return out


def expectations(clean: Any, erected: Any) -> list[dict[str, Any]]:
    """One expectation per injected change (``erected.metadata["defects"]``).

    Each: ``defect``, ``expect`` ("missing" or "deviates"), ``key`` (the deviation key for
    deviates), ``ids`` (the clean ids that must get the verdict: the removed ones; the stair;
    the moved upright; the longer bay's ledgers), ``value`` (the record's).
    """
    out = []
    for rec in erected.metadata.get("defects", []):
        name = rec["defect"]
        comps = list(rec["components"])
        if name in REMOVED:
            ids, expect, key = [i for i in comps if i not in erected], "missing", None
        elif name in DEVIATION_KEY:
            expect, key = "deviates", DEVIATION_KEY[name]
            if name == "moved_upright":
                ids = comps[:1]
            elif name == "oversized_bay":
                ids = [i for i in comps if clean[i].kind.value == "ledger"]
            else:
                ids = comps
        else:  # not part of this benchmark's vocabulary: recorded, not scored
            ids, expect, key = comps, "changed", None
        out.append(
            {
                "defect": name,
                "bay": rec.get("bay"),
                "lift": rec.get("lift"),
                "expect": expect,
                "key": key,
                "ids": ids,
                "value": rec.get("value"),
            }
        )
    return out


def sheeted_ids(clean: Any, sheeted_bays: Iterable[str]) -> set[str]:
    """Ids of the clean components that belong to a sheeted bay (``bay`` set to it)."""
    bays = set(sheeted_bays)
    return {c.id for c in clean.components if c.bay in bays}


def true_transform(site: ComplianceSite, clean: Any, fmt: str) -> np.ndarray:
    """The design frame -> input frame, 4 x 4 (for ``mirrored``: after the mirror)."""
    t = np.asarray(site.placement().matrix, dtype=np.float64)
    if fmt in ("dxf", "sheet"):
        from scaffscan.drawing import design_origin

        shift = np.eye(4)
        shift[:3, 3] = design_origin(clean)
        t = t @ shift
    return t


def design_box(clean: Any, fmt: str) -> np.ndarray:
    """The 8 corners (8, 3) of the clean design's bounding box in the design frame."""
    pts = np.concatenate(
        [
            _geometry(c)[:4] if hasattr(c.shape, "n_steps") else _geometry(c)
            for c in clean.components
        ]
    )
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if fmt in ("dxf", "sheet"):
        hi, lo = hi - lo, np.zeros(3)
    if fmt == "mirrored":  # the design's own frame is the mirror image
        lo, hi = np.array([-hi[0], lo[1], lo[2]]), np.array([-lo[0], hi[1], hi[2]])
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def alignment_error(
    reported: Sequence[Sequence[float]], truth: np.ndarray, box: np.ndarray, *, mirrored: bool
) -> dict[str, float]:
    """Largest box-corner displacement (m) and rotation angle (deg) of a reported transform.

    ``box`` is in the design frame; with ``mirrored`` the reported transform applies to the
    mirrored design (x -> -x), so the corners are mirrored first for both.
    """
    r = np.asarray(reported, dtype=np.float64)
    pts = box * np.array([-1.0, 1.0, 1.0]) if mirrored else box
    h = np.c_[pts, np.ones(len(pts))]
    d = (h @ r.T)[:, :3] - (h @ truth.T)[:, :3]
    rel = r[:3, :3] @ truth[:3, :3].T
    cos = float(np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0))
    return {
        "corner_m": float(np.linalg.norm(d, axis=1).max()),
        "rotation_deg": float(np.degrees(np.arccos(cos))),
    }


# ---------------------------------------------------------------- scoring (pure)


def score_compliance(
    comp: Mapping[str, Any],
    *,
    expected: Sequence[Mapping[str, Any]],
    clean_ids: Iterable[str],
    touched_ids: Iterable[str] = (),
    sheeted: Iterable[str] = (),
    id_map: Mapping[str, str] | None = None,
    unseen: Iterable[str] = (),
    points: Mapping[str, int] | None = None,
    unobservable: Iterable[str] = (),
) -> dict[str, Any]:
    """Score a report's ``compliance`` section against the changes made.

    Parameters
    ----------
    comp : mapping
        ``report.extra["compliance"]`` (``items`` with ``design_id``, ``kind``, ``status``,
        ``exceeded``, ``deviation``).
    expected : sequence of mapping
        From :func:`expectations`.
    clean_ids : iterable of str
        Every id of the clean design.
    touched_ids : iterable of str
        Clean ids removed or changed by the changes (not judged as false verdicts).
    sheeted : iterable of str
        Clean ids in a sheeted bay.
    id_map : mapping, optional
        Report design id -> clean id (``None``: the same ids).
    unseen : iterable of str
        Changed (not removed) components the scan did not show (fewer than ``MIN_POINTS`` of
        its points on them): for those ``not_observed`` is the right verdict, as is the
        expected one where the detector resolved them anyway.
    points : mapping, optional
        Clean id -> the scan's points on it (the simulator's); recorded with each false
        ``missing`` (a present component the scan did not see at all was judged absent).
    unobservable : iterable of str
        Removed components whose place the scan could not have shown: a scan of the design
        as drawn (the same stations) holds fewer than ``MIN_POINTS`` of its points on them.
        Their absence cannot be shown, so ``not_observed`` is right for them (as ``missing``
        is: they are gone; ``present`` is wrong). They are counted apart
        (``removed_unobservable``, ``removed_unobservable_ok``), not in ``removed``.
    """
    clean_set = set(clean_ids)
    verdict: dict[str, dict[str, Any]] = {}
    unmapped: list[str] = []
    extras: list[dict[str, Any]] = []
    for it in comp.get("items", []):
        if it.get("status") == "extra" or it.get("design_id") is None:
            extras.append(
                {
                    "kind": it.get("kind"),
                    "as_built": it.get("as_built"),
                    "location": it.get("location"),
                }
            )
            continue
        did = str(it["design_id"])
        cid = did if id_map is None else id_map.get(did)
        if cid is None or cid not in clean_set:
            unmapped.append(did)
            continue
        verdict[cid] = it

    def status(cid: str) -> str:
        it = verdict.get(cid)
        return "no_verdict" if it is None else str(it.get("status"))

    changes = []
    removed_total = removed_missing = removed_present = 0
    blind, blind_ok = set(unobservable), 0
    dev_total = dev_ok = 0
    hidden_changed = set(unseen)
    for e in expected:
        got = []
        for cid in e["ids"]:
            it = verdict.get(cid)
            exceeded = list(it.get("exceeded") or ()) if it else []
            ok = (status(cid) == e["expect"]) and (e["key"] is None or e["key"] in exceeded)
            if e["expect"] != "missing" and cid in hidden_changed:
                ok = ok or status(cid) == "not_observed"
            if e["expect"] == "missing" and cid in blind:
                ok = ok or status(cid) == "not_observed"
            got.append(
                {
                    "id": cid,
                    "status": status(cid),
                    "exceeded": exceeded,
                    "ok": ok,
                    "deviation": dict(it.get("deviation") or {}) if it else {},
                    "evidence": dict(it.get("evidence") or {}) if it else {},
                }
            )
        if e["expect"] == "missing":
            seen = [g for g in got if g["id"] not in blind]
            removed_total += len(seen)
            removed_missing += sum(g["ok"] for g in seen)
            blind_ok += sum(g["ok"] for g in got if g["id"] in blind)
            removed_present += sum(g["status"] == "present" for g in got)
        elif e["expect"] == "deviates":
            dev_total += 1
            dev_ok += bool(got) and all(g["ok"] for g in got)
        changes.append(
            {**dict(e), "verdicts": got, "reported": bool(got) and all(g["ok"] for g in got)}
        )

    hidden = set(sheeted)
    hidden_counts: dict[str, int] = {}
    for cid in sorted(hidden):
        s = status(cid)
        hidden_counts[s] = hidden_counts.get(s, 0) + 1
    unchanged = sorted(clean_set - set(touched_ids) - hidden)
    false_missing = [
        {
            "id": c,
            "kind": verdict[c].get("kind"),
            "points": None if points is None else int(points.get(c, 0)),
            "evidence": dict(verdict[c].get("evidence") or {}),
        }
        for c in unchanged
        if status(c) == "missing"
    ]
    false_dev = [
        {
            "id": c,
            "kind": verdict[c].get("kind"),
            "exceeded": list(verdict[c].get("exceeded") or ()),
        }
        for c in unchanged
        if status(c) == "deviates"
    ]
    # the share of a matched tube's points that are its own (beside a board): on unchanged
    # present tubes and on tubes matched to a removed component (what the threshold separates)
    removed_ids = {i for e in expected if e["expect"] == "missing" for i in e["ids"]}
    own_present = [
        float(verdict[c]["evidence"]["own_share"])
        for c in unchanged
        if status(c) == "present" and "own_share" in (verdict[c].get("evidence") or {})
    ]
    own_refused = [  # unchanged tubes left not_observed because they were not confirmed
        float(verdict[c]["evidence"]["own_share"])
        for c in unchanged
        if status(c) == "not_observed" and "own_share" in (verdict[c].get("evidence") or {})
    ]
    own_removed = [
        float(verdict[c]["evidence"]["own_share"])
        for c in sorted(removed_ids)
        if c in verdict and "own_share" in (verdict[c].get("evidence") or {})
    ]
    unchanged_counts: dict[str, int] = {}
    for c in unchanged:
        unchanged_counts[status(c)] = unchanged_counts.get(status(c), 0) + 1
    return {
        "changes": changes,
        "removed": removed_total,
        "removed_missing": removed_missing,
        "removed_present": removed_present,
        "removed_unobservable": len(blind & removed_ids),
        "removed_unobservable_ok": blind_ok,
        "deviations": dev_total,
        "deviations_reported": dev_ok,
        "hidden": {
            "n": len(hidden),
            "statuses": hidden_counts,
            "ok": bool(hidden) and set(hidden_counts) <= {"not_observed"},
        },
        "unchanged": {"n": len(unchanged), "statuses": unchanged_counts},
        "false_missing": false_missing,
        "false_deviates": false_dev,
        "extras": extras,
        "unmapped_design_ids": unmapped,
        "no_verdict": sorted(c for c in clean_set if c not in verdict),
        "own_share_present": own_present,
        "own_share_refused": own_refused,
        "own_share_removed": own_removed,
    }


def study_case(score: Mapping[str, Any]) -> dict[str, Any] | None:
    """The 7-versus-8 steps case: the extra_stair_step change and whether it was reported."""
    for ch in score.get("changes", []):
        if ch["defect"] == "extra_stair_step":
            dev = ch["verdicts"][0]["deviation"] if ch["verdicts"] else {}
            return {
                "reported": ch["reported"],
                "built_steps": ch["value"],
                "steps_deviation": dev.get("steps"),
            }
    return None


# ---------------------------------------------------------------- running


def id_map_for(path: Path, clean: Any) -> dict[str, str]:
    """Read design ids -> clean ids, by matching the read design to the clean model."""
    from scaffscan.drawing import design_origin
    from scaffscan.geometry import RigidTransform
    from scaffscan.model import match_components
    from scaffscan.pipeline import read_design

    design = read_design(str(path)).model
    ref = clean.transformed(RigidTransform(translation=-design_origin(clean)))
    m = match_components(design, ref)
    return {p.detected: p.truth for p in m.pairs if p.same_kind}


def _bad_run(site: ComplianceSite, fmt: str, cloud: Any, path: Path) -> dict[str, Any]:
    from scaffscan.errors import DesignMismatchError
    from scaffscan.pipeline import inspect

    t0 = time.perf_counter()
    row: dict[str, Any] = {
        "site": site.name,
        "scanner": site.scanner,
        "format": fmt,
        "bad": True,
        "ok": True,
    }
    try:
        report = inspect(cloud, design=str(path), rules=None)
    except DesignMismatchError as exc:
        msg = str(exc)
        row.update(raised="DesignMismatchError", message=msg)
        says_units = "unit" in msg.lower() or "mm" in msg.lower() or "millim" in msg.lower()
        row["passed"] = fmt == "other" or (fmt == "mm" and says_units)
    except Exception as exc:  # a benchmark records the failure and goes on
        row.update(
            ok=False,
            passed=False,
            error=f"{type(exc).__name__}: {exc}",
            trace=traceback.format_exc(limit=6),
        )
    else:
        comp = report.extra.get("compliance") or {}
        statuses: dict[str, int] = {}
        for it in comp.get("items", []):
            statuses[it["status"]] = statuses.get(it["status"], 0) + 1
        row.update(
            raised=None,
            mirrored=comp.get("mirrored"),
            statuses=statuses,
            warnings=comp.get("warnings"),
            n_inliers=comp.get("n_inliers"),
        )
        row["passed"] = fmt == "mirrored" and bool(comp.get("mirrored"))
        if fmt == "mirrored":
            clean = site.clean()
            err = alignment_error(
                comp["transform"],
                true_transform(site, clean, "json"),
                design_box(clean, "mirrored"),
                mirrored=True,
            )
            row["alignment"] = err
    row["inspect_seconds"] = round(time.perf_counter() - t0, 2)
    return row


def station_files(cloud: Any, heads: Any, folder: Path, name: str) -> dict[str, Any]:
    """The scan written as a scanner's files carry its stations, read back as ``scaffscan
    inspect`` reads them (no stations file): ``e57``, one scan a station with its pose (the
    translation where the scanner stood); ``las``, ``point_source_id`` per point (no
    ``station`` field) and the poses file beside it. Each: (cloud, StationSource)."""
    from scaffscan.io import read_cloud, write_cloud
    from scaffscan.pipeline import poses_path_for, resolve_stations, write_poses

    folder.mkdir(parents=True, exist_ok=True)
    e57 = folder / f"{name}.e57"
    write_cloud(cloud, e57, stations=heads)
    las = folder / f"{name}.laz"
    ids = np.asarray(cloud["station"]).astype(np.uint16)
    write_cloud(cloud.without_fields("station").with_fields(point_source_id=ids), las)
    write_poses(heads, poses_path_for(las))
    return {
        "e57": resolve_stations(e57, read_cloud(e57)),
        "las": resolve_stations(las, read_cloud(las)),
    }


def run_site(
    site: ComplianceSite, folder: Path, *, from_files: bool = False
) -> list[dict[str, Any]]:
    """Scan one site and inspect it against each of its designs; one row per design. With
    ``from_files``, TLS runs are inspected again from the scan written as E57 and as LAS
    (:func:`station_files`), the stations taken from the files."""
    from scaffscan.pipeline import inspect

    t0 = time.perf_counter()
    clean = site.clean()
    erected = site.erected(clean)
    expected = expectations(clean, erected)
    changed = touched(clean, erected)
    hidden = sheeted_ids(clean, site.sheeted_bays)
    cloud, counts = site.scan_and_counts(erected)
    heads = site.stations(erected)
    unseen = sorted(
        i for e in expected if e["expect"] != "missing" for i in e["ids"]
        if counts.get(i, 0) < MIN_POINTS
    )  # fmt: skip
    files = (
        station_files(cloud, heads, folder, site.name) if from_files and heads is not None else {}
    )
    scan_s = time.perf_counter() - t0
    base = {
        "site": site.name,
        "scanner": site.scanner,
        "points": len(cloud),
        "n_design": len(clean),
        "scan_seconds": round(scan_s, 1),
        "stations": 0 if heads is None else len(heads),
        "unseen_changed": unseen,
    }

    def _score(comp: Mapping[str, Any], id_map: Any, blind: Sequence[str]) -> dict[str, Any]:
        return score_compliance(
            comp,
            expected=expected,
            clean_ids=[c.id for c in clean],
            touched_ids=changed,
            sheeted=hidden,
            id_map=id_map,
            unseen=unseen,
            points=counts,
            unobservable=blind,
        )

    rows: list[dict[str, Any]] = []
    scored: list[tuple[dict[str, Any], Mapping[str, Any], Any]] = []
    for fmt in site.formats:
        row: dict[str, Any] = {**base, "format": fmt, "bad": False}
        try:
            path = site.write_design(fmt, clean, folder)
            id_map = None if fmt == "json" else id_map_for(path, clean)
            t1 = time.perf_counter()
            report = inspect(cloud, design=str(path), rules=None)
            row["inspect_seconds"] = round(time.perf_counter() - t1, 2)
            comp = report.extra["compliance"]
            score = _score(comp, id_map, ())
            if heads is not None:  # the same with the stations given (--stations): a figure
                t2 = time.perf_counter()
                seen = inspect(cloud, design=str(path), rules=None, stations=heads)
                s2 = _score(seen.extra["compliance"], id_map, ())
                row["with_stations"] = {
                    "inspect_seconds": round(time.perf_counter() - t2, 2),
                    "removed": s2["removed"],
                    "removed_missing": s2["removed_missing"],
                    "removed_present": s2["removed_present"],
                    "false_missing": s2["false_missing"],
                    "not_missing": [
                        {"ids": c["ids"], "verdicts": c["verdicts"]}
                        for c in s2["changes"]
                        if c["expect"] == "missing" and not c["reported"]
                    ],
                }
            for kind, (fcloud, src) in files.items():  # stations from the scan's files
                t3 = time.perf_counter()
                got = inspect(fcloud, design=str(path), rules=None, stations=src)
                s3 = _score(got.extra["compliance"], id_map, ())
                pos = np.asarray(src.positions) if src.positions is not None else None
                row[f"from_{kind}"] = {
                    "inspect_seconds": round(time.perf_counter() - t3, 2),
                    "source": src.source,
                    "n_stations": 0 if pos is None else len(pos),
                    "position_error_m": None
                    if pos is None or pos.shape != np.shape(heads)
                    else round(float(np.abs(pos - heads).max()), 6),
                    "removed": s3["removed"],
                    "removed_missing": s3["removed_missing"],
                    "removed_present": s3["removed_present"],
                    "false_missing": s3["false_missing"],
                }
            scored.append((row, comp, id_map))
            align = alignment_error(
                comp["transform"],
                true_transform(site, clean, fmt),
                design_box(clean, fmt),
                mirrored=bool(comp.get("mirrored")),
            )
            row.update(
                ok=True,
                alignment=align,
                rmse=comp.get("rmse"),
                n_inliers=comp.get("n_inliers"),
                n_design_uprights=comp.get("n_design_uprights"),
                mirrored=comp.get("mirrored"),
                ambiguous=comp.get("ambiguous"),
                warnings=comp.get("warnings"),
                summary=comp.get("summary"),
                mapped=None if id_map is None else len(id_map),
                score=score,
                study=study_case(score) if site.name.startswith("study") else None,
            )
        except Exception as exc:  # a benchmark records the failure and goes on
            row.update(
                ok=False, error=f"{type(exc).__name__}: {exc}", trace=traceback.format_exc(limit=8)
            )
        rows.append(row)
    _unobservable(site, clean, scored, _score)
    for row in rows:
        print(run_line(row), flush=True)
    for fmt in site.bad:
        path = site.write_design(fmt, clean, folder)
        row = {**base, **_bad_run(site, fmt, cloud, path)}
        rows.append(row)
        print(run_line(row), flush=True)
    return rows


def _unobservable(
    site: ComplianceSite,
    clean: Any,
    scored: Sequence[tuple[dict[str, Any], Mapping[str, Any], Any]],
    score: Any,
) -> None:
    """Where a removed component was not reported ``missing``, scan the design as drawn (the
    same stations and seed) and count its points there: under ``MIN_POINTS`` the scan could
    not have shown it had it stood, so its absence cannot be shown either (see
    :func:`score_compliance`'s ``unobservable``); the rows are scored again with those."""
    missed = {
        g["id"]
        for row, _, _ in scored
        for ch in row["score"]["changes"]
        if ch["expect"] == "missing"
        for g in ch["verdicts"]
        if not g["ok"]
    }
    if not missed:
        return
    _, drawn = site.scan_and_counts(clean)
    blind = sorted(i for i in missed if drawn.get(i, 0) < MIN_POINTS)
    for row, comp, id_map in scored:
        row["missed_removed_drawn_points"] = {i: int(drawn.get(i, 0)) for i in sorted(missed)}
        if blind:
            row["score"] = score(comp, id_map, blind)
            if row.get("study") is not None:
                row["study"] = study_case(row["score"])


# ---------------------------------------------------------------- targets and printing


def _check(name: str, value: Any, target: Any, met: bool) -> dict[str, Any]:
    return {"target": name, "value": value, "goal": target, "met": bool(met)}


def check_targets(rows: Sequence[Mapping[str, Any]], *, big_run: bool) -> list[dict[str, Any]]:
    good = [r for r in rows if r.get("ok") and not r.get("bad") and "score" in r]
    tls = [r for r in good if r["scanner"] == "tls" and not str(r["site"]).startswith("big")]
    out = []
    if tls:
        m = max(r["alignment"]["corner_m"] for r in tls)
        d = max(r["alignment"]["rotation_deg"] for r in tls)
        out.append(
            _check(
                "TLS alignment: box-corner error (m, max)",
                round(m, 4),
                "<= 0.01",
                m <= ALIGN_TARGET_M,
            )
        )
        out.append(
            _check(
                "TLS alignment: rotation error (deg, max)",
                round(d, 4),
                "<= 0.1",
                d <= ALIGN_TARGET_DEG,
            )
        )
    rem = sum(r["score"]["removed"] for r in good)
    if rem:
        got = sum(r["score"]["removed_missing"] for r in good)
        pres = sum(r["score"]["removed_present"] for r in good)
        out.append(
            _check(
                "removed components reported missing (where the scan could show them)",
                f"{got}/{rem}",
                "100 %",
                got == rem,
            )
        )
        out.append(_check("removed components reported present", pres, "0", pres == 0))
    dev = sum(r["score"]["deviations"] for r in good)
    if dev:
        dok = sum(r["score"]["deviations_reported"] for r in good)
        out.append(
            _check("deviations reported with the right key", f"{dok}/{dev}", "100 %", dok == dev)
        )
    studies = [r for r in good if r.get("study")]
    if studies:
        ok = all(r["study"]["reported"] for r in studies)
        out.append(
            _check(
                "7-versus-8 steps reported",
                f"{sum(r['study']['reported'] for r in studies)}/{len(studies)}",
                "all",
                ok,
            )
        )
    hid = [r for r in good if r["score"]["hidden"]["n"]]
    if hid:
        ok_n = sum(r["score"]["hidden"]["ok"] for r in hid)
        out.append(
            _check(
                "sheeted bay: all not_observed (none missing, none present)",
                f"{ok_n}/{len(hid)}",
                "all",
                ok_n == len(hid),
            )
        )
    for fmt, what in (
        ("other", "another scaffold's design refused"),
        ("mm", "design in millimetres refused, naming the units"),
        ("mirrored", "mirrored design flagged mirrored"),
    ):
        bad = [r for r in rows if r.get("bad") and r["format"] == fmt]
        if bad:
            n = sum(bool(r.get("passed")) for r in bad)
            out.append(_check(what, f"{n}/{len(bad)}", "all", n == len(bad)))
    if big_run:
        big = [r for r in good if str(r["site"]).startswith("big")]
        secs = max((r["inspect_seconds"] for r in big), default=None)
        sized = bool(big) and all(r["points"] >= 10e6 and r["n_design"] >= 300 for r in big)
        out.append(
            _check(
                "10M points vs a 300-component design: inspect (s)",
                secs,
                "<= 90",
                secs is not None and secs <= BIG_TARGET_S and sized,
            )
        )
    failed = [r for r in rows if not r.get("ok")]
    out.append(_check("no run failed", len(failed), "0", not failed))
    return out


def _ratio(a: int, b: int) -> str:
    return f"{a}/{b}"


def info_figures(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Figures with no target: false verdicts on unchanged components, extras, SLAM alignment."""
    good = [r for r in rows if r.get("ok") and not r.get("bad") and "score" in r]
    slam = [r for r in good if r["scanner"] == "slam"]
    unchanged = sum(r["score"]["unchanged"]["n"] for r in good)
    return {
        "unchanged components judged": unchanged,
        "false missing (unchanged reported missing)": sum(
            len(r["score"]["false_missing"]) for r in good
        ),
        "false deviates (unchanged reported deviates)": sum(
            len(r["score"]["false_deviates"]) for r in good
        ),
        "unchanged not_observed": sum(
            r["score"]["unchanged"]["statuses"].get("not_observed", 0) for r in good
        ),
        "false missing by kind": _by_kind(x for r in good for x in r["score"]["false_missing"]),
        "removed components the scan could not have shown (< 20 points on them in a scan of "
        "the design as drawn; not_observed or missing is right)": sum(
            r["score"].get("removed_unobservable", 0) for r in good
        ),
        "  of those reported not_observed or missing": sum(
            r["score"].get("removed_unobservable_ok", 0) for r in good
        ),
        "false missing the scan held no point of (not seen at all)": sum(
            x.get("points") == 0 for r in good for x in r["score"]["false_missing"]
        ),
        "false deviates by kind (exceeded)": _by_kind(
            {"kind": f"{x['kind']} ({', '.join(x['exceeded'])})"}
            for r in good
            for x in r["score"]["false_deviates"]
        ),
        "changed components the scan did not show (< 20 points; not_observed is right)": sum(
            len(r.get("unseen_changed", ())) for r in good
        ),
        "with the scanner stations (--stations, TLS runs): removed reported missing": _ratio(
            sum(r["with_stations"]["removed_missing"] for r in good if "with_stations" in r),
            sum(r["with_stations"]["removed"] for r in good if "with_stations" in r),
        ),
        "  removed reported present": sum(
            r["with_stations"]["removed_present"] for r in good if "with_stations" in r
        ),
        "  false missing": sum(
            len(r["with_stations"]["false_missing"]) for r in good if "with_stations" in r
        ),
        "  inspect (s) on the big site with its stations": [
            r["with_stations"]["inspect_seconds"]
            for r in good
            if "with_stations" in r and r["site"].startswith("big")
        ],
        "  the same TLS runs without the stations: false missing": sum(
            len(r["score"]["false_missing"]) for r in good if "with_stations" in r
        ),
        **{
            f"stations from the {label} (no stations file): runs": sum(
                f"from_{kind}" in r for r in good
            )
            for kind, label in _FILE_KINDS.items()
        },
        **_file_figures(good),
        "extras": sum(len(r["score"]["extras"]) for r in good),
        "extras by kind": _by_kind(x for r in good for x in r["score"]["extras"]),
        "own share of present tubes beside boards, TLS (min / 5th percentile)": _spread(
            x for r in good if r["scanner"] == "tls" for x in r["score"]["own_share_present"]
        ),
        "own share of present tubes beside boards, SLAM (min / 5th percentile)": _spread(
            x for r in good if r["scanner"] == "slam" for x in r["score"]["own_share_present"]
        ),
        "unchanged tubes not confirmed (own share below 0.3)": sum(
            len(r["score"]["own_share_refused"]) for r in good
        ),
        "own share of tubes detected where one was removed (max)": max(
            (round(x, 2) for r in good for x in r["score"]["own_share_removed"]), default=None
        ),
        "SLAM alignment: box-corner error (m, max)": max(
            (round(r["alignment"]["corner_m"], 4) for r in slam), default=None
        ),
        "SLAM alignment: rotation error (deg, max)": max(
            (round(r["alignment"]["rotation_deg"], 4) for r in slam), default=None
        ),
    }


_FILE_KINDS = {
    "e57": "E57 scan poses",
    "las": "LAS point_source_id and poses file",
}


def _file_figures(good: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The figures of the runs inspected from the scan's files (``--from-files``)."""
    out: dict[str, Any] = {}
    for kind, label in _FILE_KINDS.items():
        rows = [r[f"from_{kind}"] for r in good if f"from_{kind}" in r]
        if not rows:
            continue
        errs = [x["position_error_m"] for x in rows if x["position_error_m"] is not None]
        out[f"  {label}: false missing"] = sum(len(x["false_missing"]) for x in rows)
        out[f"  {label}: removed reported missing"] = _ratio(
            sum(x["removed_missing"] for x in rows), sum(x["removed"] for x in rows)
        )
        out[f"  {label}: removed reported present"] = sum(x["removed_present"] for x in rows)
        out[f"  {label}: station position error, max (m)"] = max(errs) if errs else None
        out[f"  {label}: sources"] = sorted({x["source"] for x in rows})
    return out


def _spread(values: Iterable[float]) -> str | None:
    v = np.asarray(list(values), dtype=np.float64)
    if not len(v):
        return None
    return f"{v.min():.2f} / {np.percentile(v, 5):.2f} (n={len(v)})"


def _by_kind(items: Iterable[Mapping[str, Any]]) -> str:
    counts: dict[str, int] = {}
    for x in items:
        counts[str(x.get("kind"))] = counts.get(str(x.get("kind")), 0) + 1
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "-"


def run_line(r: Mapping[str, Any]) -> str:
    head = f"{r['site']:<16} {r['scanner']:<4} {r['format']:<8}"
    if not r.get("ok"):
        return f"{head} FAILED: {str(r.get('error'))[:160]}"
    if r.get("bad"):
        what = r.get("raised") or f"mirrored={r.get('mirrored')}"
        return (
            f"{head} {'pass' if r.get('passed') else 'FAIL'}: {what} "
            f"{str(r.get('message') or '')[:100]} ({r['inspect_seconds']} s)"
        )
    s, a = r["score"], r["alignment"]
    return (
        f"{head} {r['points'] / 1e6:5.2f}M {r['inspect_seconds']:6.1f} s  align "
        f"{1000 * a['corner_m']:.1f} mm {a['rotation_deg']:.3f} deg  missing "
        f"{s['removed_missing']}/{s['removed']} (present {s['removed_present']})  dev "
        f"{s['deviations_reported']}/{s['deviations']}  false miss/dev "
        f"{len(s['false_missing'])}/{len(s['false_deviates'])}  extras {len(s['extras'])}"
        + (f"  hidden {s['hidden']['statuses']}" if s["hidden"]["n"] else "")
    )


def markdown(
    rows: Sequence[Mapping[str, Any]], targets: Sequence[Mapping[str, Any]], info: Mapping[str, Any]
) -> str:
    def f(v: Any) -> str:
        return "-" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))

    lines = ["| target | goal | measured | met |", "| --- | --- | --- | --- |"]
    for t in targets:
        lines.append(
            f"| {t['target']} | {t['goal']} | {f(t['value'])} | {'yes' if t['met'] else 'no'} |"
        )
    lines += ["", "| figure (no target) | measured |", "| --- | --- |"]
    lines += [f"| {k} | {f(v)} |" for k, v in info.items()]
    lines += [
        "",
        "| site | scanner | design | points | inspect s | align mm / deg | inliers | "
        "removed missing (present) | deviations | false missing / deviates | extras | "
        "hidden |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        if not r.get("ok"):
            lines.append(
                f"| {r['site']} | {r['scanner']} | {r['format']} | | | FAILED: "
                f"{str(r.get('error'))[:80]} | | | | | | |"
            )
            continue
        if r.get("bad"):
            what = r.get("raised") or f"mirrored={r.get('mirrored')}"
            lines.append(
                f"| {r['site']} | {r['scanner']} | {r['format']} (bad) | | "
                f"{r['inspect_seconds']} | {'pass' if r['passed'] else 'FAIL'}: {what} "
                f"| | | | | | |"
            )
            continue
        s, a = r["score"], r["alignment"]
        hid = s["hidden"]["statuses"] if s["hidden"]["n"] else "-"
        lines.append(
            f"| {r['site']} | {r['scanner']} | {r['format']} | {r['points'] / 1e6:.2f}M | "
            f"{r['inspect_seconds']} | {1000 * a['corner_m']:.1f} / {a['rotation_deg']:.3f} | "
            f"{r.get('n_inliers')}/{r.get('n_design_uprights')} | "
            f"{s['removed_missing']}/{s['removed']} ({s['removed_present']}) | "
            f"{s['deviations_reported']}/{s['deviations']} | "
            f"{len(s['false_missing'])} / {len(s['false_deviates'])} | {len(s['extras'])} | {hid} |"
        )
    lines += ["", "Changes per site:", ""]
    for site in dict.fromkeys(r["site"] for r in rows):
        lines.append(f"- {site}: {describe(BY_NAME[site]) or 'none'}")
    return "\n".join(lines) + "\n"


def _header() -> str:
    """The report's opening: what it measures, the command, machine, date and commit."""
    return report_header(
        "Design compliance",
        (
            "Simulated sites erected with known differences from their design (removed and moved "
            "components, a longer bay, a step more or fewer, a sheeted bay), scanned by "
            "terrestrial stations or a SLAM walk, each checked against its design given as "
            "design.json, DXF and drawing sheets, plus designs that must be refused or flagged."
        ),
        command=command_line("bench_compliance.py", sys.argv[1:]),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick sites only (no big site)")
    ap.add_argument("--sites", help="comma-separated site names (default: all)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    ap.add_argument(
        "--from-files",
        action="store_true",
        help="inspect TLS runs again from the scan written as E57 (scan poses) and LAS "
        "(point_source_id and poses file), the stations read from the files",
    )
    ap.add_argument(
        "--seed-offset",
        type=int,
        default=0,
        help="add this to every site's seed: held-out scenes (other draws of every change)",
    )
    ap.add_argument("--no-big", action="store_true", help="leave out the big site")
    ap.add_argument(
        "--formats", help="comma-separated design formats to check against (default: each site's)"
    )
    args = ap.parse_args(argv)
    chosen = [s for s in SITES if (s.quick if args.quick else True)]
    if args.sites:
        names = [n.strip() for n in args.sites.split(",") if n.strip()]
        unknown = [n for n in names if n not in BY_NAME]
        if unknown:
            print(
                f"bench_compliance: unknown site {unknown[0]!r}; known: {', '.join(BY_NAME)}",
                file=sys.stderr,
            )
            return 2
        chosen = [BY_NAME[n] for n in names]
    if args.no_big:
        chosen = [s for s in chosen if not s.big]
    if args.formats:
        keep = {f.strip() for f in args.formats.split(",") if f.strip()}
        chosen = [replace(s, formats=tuple(f for f in s.formats if f in keep)) for s in chosen]
    if args.seed_offset:
        chosen = [replace(s, seed=s.seed + args.seed_offset) for s in chosen]
    src_start = src_state()
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="bench-compliance-") as tmp:
        for site in chosen:
            try:
                rows += run_site(site, Path(tmp) / site.name, from_files=args.from_files)
            except Exception as exc:  # the scan itself failed
                rows.append(
                    {
                        "site": site.name,
                        "scanner": site.scanner,
                        "format": "-",
                        "ok": False,
                        "error": f"{type(exc).__name__}: {exc}",
                        "trace": traceback.format_exc(limit=8),
                    }
                )
                print(run_line(rows[-1]), flush=True)
    big_run = any(s.big for s in chosen)
    targets = check_targets(rows, big_run=big_run)
    info = info_figures(rows)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_compliance_quick" if (args.quick or args.sites) else "bench_compliance"
    if args.from_files:
        stem += "_files"
    if args.seed_offset:
        stem += f"_heldout{args.seed_offset}"
    doc = {
        "benchmark": "bench_compliance",
        "sites": [s.to_dict() for s in chosen],
        "runs": rows,
        "targets": targets,
        "figures": info,
        "wall_seconds": round(wall, 1),
        "src": {
            "start": src_start,
            "end": (src_end := src_state()),
            "changed_during_run": src_start["digest"] != src_end["digest"],
        },
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
    }
    (out / f"{stem}.json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    md = markdown(rows, targets, info)
    md += f"\nsrc {str(src_start['commit'])[:10]} digest {src_start['digest']}"
    md += (
        f" (uncommitted: {', '.join(src_start['uncommitted'])})" if src_start["uncommitted"] else ""
    )
    md += "; src changed during the run.\n" if doc["src"]["changed_during_run"] else ".\n"
    (out / f"{stem}.md").write_text(_header() + md)
    met = sum(t["met"] for t in targets)
    print(
        f"bench_compliance: {len(chosen)} sites, {len(rows)} runs; targets met "
        f"{met}/{len(targets)}; false missing {info['false missing (unchanged reported missing)']}"
        f", false deviates {info['false deviates (unchanged reported deviates)']}, extras "
        f"{info['extras']}; wall {wall:.0f} s"
    )
    return 0 if met == len(targets) else 1


if __name__ == "__main__":
    raise SystemExit(main())
