"""Benchmark: the safety rules on simulated sites with injected defects.

For each site of ``benchmarks/rule_sites.py``: simulate it (in a child process), hand the cloud,
with the simulator's ``label`` and ``component`` fields removed, to
``scaffscan.pipeline.inspect`` (default rule pack) in a fresh child process, and score the
report's findings and bay statuses against the truth's defect records
(``metadata["defects"]``) and sheeted bays (``metadata["sheeted_bays"]``):

- **recall** per defect type: an injected defect is *found* when a finding with its code lies at
  its place: same lift (finding z within ``LIFT_DZ`` of the truth lift's deck) unless the defect
  is bay-wide (lift ``None``), and in plan inside the truth bay's rectangle grown by
  ``PLAN_MARGIN`` (``missing_brace``: within ``BRACE_BAYS`` bay lengths of the bay's centre, as
  its finding sits at the centre of the unbraced run; ``upright_out_of_plumb``: within
  ``UPRIGHT_DIST`` of the truth upright's axis in plan). Report bay ids are not the truth's, so
  everything is matched by geometry, in the truth's own levelled frame (the placement undone).
- **precision**: findings other than ``not_observed`` that match an injected defect, over all
  findings other than ``not_observed``. Every unmatched finding is listed (rule, defect,
  severity, message) with ``at_defect`` naming a defect at whose place it lies (any code: a
  consequence, e.g. a toe-board reported missing where the platform is missing), and a second,
  lenient precision counts those as true.
- **verdicts**: every truth bay a defect concerns (an upright's bays, else the record's bay)
  must not be ``safe`` in the report (the report bays over it: whose centre lies in it, or in
  which its centre lies, as when two bays were merged); a violation is a defect with such a
  bay judged ``safe``. On defect-free sites, critical findings are counted.
- **hidden bays**: each sheeted truth bay must be reported ``not_observed`` (a report bay in it
  has that status, or a ``not_observed`` finding lies in it), never ``safe``, and no
  ``missing_*`` finding may lie in it or on its edges (its rectangle grown by
  ``HIDDEN_MARGIN``: a neighbour's "open end" facing the hidden bay counts).
- as a control, the rules are also run on the truth model itself (``truth_check``): a rule that
  misfires on the truth is a rule problem, not a detection one.

Writes ``benchmarks/results/bench_rules.json`` and ``benchmarks/results/bench_rules.md``,
prints one line per site and one summary line. Exit code 0 when every target is met, 1 when
one is missed or a site failed.

    python benchmarks/bench_rules.py [--quick] [--sites NAME,...] [--in-process]
                                     [--save DIR | --rescore DIR]

The children run a snapshot of ``src/scaffscan`` copied at the start (``--live``: the live
tree), so that edits made by others during the run do not mix code versions across sites; the
JSON records the commit, the uncommitted files and the digests.
``--save DIR`` keeps each site's truth and report; ``--rescore DIR`` scores them again without
simulating or inspecting (the wall time then is the scoring's; inspect times are the saved
ones). ``--quick`` and ``--sites`` write ``bench_rules_quick.json``/``.md``, so that the full
run's result files stay as they are.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _provenance import SRC, command_line, digest, json_default, report_header, src_state
from rule_sites import BY_NAME, RULE_DEFECTS, SITES, defect_bays
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay, Finding, Report, ScaffoldModel, Severity, Tube
from sites import SiteSpec

RESULTS = Path(__file__).resolve().parent / "results"
HIDDEN_FIELDS = ("label", "component")
"""Simulator truth fields the inspection must not see."""

CODE: dict[str, str] = {d: d for d in RULE_DEFECTS}
"""Injected defect (simulator name) -> the finding code that reports it."""
LIFT_DZ = 1.2
"""A finding is at a truth lift when its z is within this of the lift's deck, metres."""
PLAN_MARGIN = 0.5
"""A finding is in a truth bay when it lies in its plan rectangle grown by this, metres."""
BRACE_BAYS = 1.5
"""A missing-brace finding is within this many bay lengths of the bay it was removed from."""
UPRIGHT_DIST = 0.3
"""An out-of-plumb finding is within this of the truth upright's axis in plan, metres."""
HIDDEN_MARGIN = 0.15
"""A finding is in (or on the edge of) a hidden bay within its rectangle grown by this, m."""


RECALL_TARGET = 1.0
PRECISION_TARGET = 0.95


# ---------------------------------------------------------------- scoring (pure)


def local_frame(truth: ScaffoldModel) -> RigidTransform:
    """Input frame -> the truth's levelled local frame (the simulator's placement undone)."""
    placed = truth.metadata.get("placement")
    if not placed:
        return RigidTransform.identity()
    return RigidTransform.from_matrix(placed["matrix"]).inverse()


def _in_rect(point: np.ndarray, bay: Bay, margin: float) -> bool:
    c = bay.corners[:, :2]
    o, e1, e2 = c[0], c[1] - c[0], c[3] - c[0]
    rel = np.asarray(point[:2], dtype=np.float64) - o
    s = float(rel @ e1 / (e1 @ e1))
    t = float(rel @ e2 / (e2 @ e2))
    m1 = margin / float(np.linalg.norm(e1))
    m2 = margin / float(np.linalg.norm(e2))
    return -m1 <= s <= 1 + m1 and -m2 <= t <= 1 + m2


def _bay_length(bay: Bay) -> float:
    """Plan length along the façade (local x), metres."""
    c = bay.corners[:, :2]
    return float(max(abs(c[1, 0] - c[0, 0]), abs(c[3, 0] - c[0, 0])))


def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    n = float(d @ d)
    t = 0.0 if n < 1e-12 else float(np.clip((p - a) @ d / n, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * d)))


def _deck_z(bay: Bay, lift: int) -> float | None:
    return next((lf.z for lf in bay.lifts if lf.lift == lift), None)


def at_place(loc: np.ndarray, record: Mapping[str, Any], truth: ScaffoldModel) -> bool:
    """Whether a point (truth local frame) lies at the place of a defect record (any code)."""
    bay = truth.bay(record["bay"])
    lift = record.get("lift")
    if lift is not None:
        z = _deck_z(bay, lift)
        if z is None or abs(float(loc[2]) - z) > LIFT_DZ:
            return False
    name = record["defect"]
    if name == "upright_out_of_plumb":
        shape = truth[record["components"][0]].shape
        assert isinstance(shape, Tube)
        return _seg_dist(loc[:2], shape.start[:2], shape.end[:2]) <= UPRIGHT_DIST
    if name == "missing_brace":
        dist = float(np.linalg.norm(loc[:2] - bay.centre[:2]))
        return dist <= BRACE_BAYS * _bay_length(bay)
    return _in_rect(loc, bay, PLAN_MARGIN)


def matches(f: Finding, loc: np.ndarray, record: Mapping[str, Any], truth: ScaffoldModel) -> bool:
    """Whether finding ``f`` (at ``loc``, truth local frame) reports defect ``record``."""
    code = CODE.get(record["defect"])
    return code is not None and f.defect == code and at_place(loc, record, truth)


def _covering(report_bays: Sequence[Bay], truth_bay: Bay) -> list[Bay]:
    """Report bays (truth local frame) over ``truth_bay``: its centre in theirs or theirs in it.

    The second test catches a report bay that merged the truth bay with a neighbour.
    """
    return [
        b
        for b in report_bays
        if _in_rect(b.centre, truth_bay, 0.0) or _in_rect(truth_bay.centre, b, 0.0)
    ]


def _finding_doc(f: Finding) -> dict[str, Any]:
    return {
        "rule": f.rule,
        "defect": f.defect,
        "severity": f.severity.value,
        "bay": f.bay,
        "lift": f.lift,
        "location": [round(float(v), 3) for v in f.location],
        "message": f.message,
    }


def score_site(
    truth: ScaffoldModel,
    findings: Sequence[Finding],
    *,
    report_bays: Sequence[Bay] = (),
    status: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Score one site's findings and bay statuses against its truth.

    Parameters
    ----------
    truth : ScaffoldModel
        The site's truth in the input frame, with ``metadata["defects"]`` (and optionally
        ``metadata["placement"]`` and ``metadata["sheeted_bays"]``).
    findings : sequence of Finding
        The report's findings, locations in the input frame.
    report_bays : sequence of Bay
        The report model's bays, in the input frame.
    status : mapping, optional
        The report's ``extra["status"]`` (``{"bays": [{"bay", "status", "lifts"}, ...]}``).

    Returns
    -------
    dict
        ``defects`` (one record per injected defect: found, matching findings, verdicts),
        ``n_findings``, ``n_true``, ``n_true_lenient``, ``n_not_observed``, ``unmatched``,
        ``violations``, ``critical``, ``hidden`` (per sheeted bay) and ``clean``.
    """
    to_local = local_frame(truth)
    local = truth.transformed(to_local)
    locs = [to_local.apply(np.asarray(f.location)[None, :])[0] for f in findings]
    rbays = [b.transformed(to_local) for b in report_bays]
    bay_status = {b["bay"]: b for b in (status or {}).get("bays", [])}
    records = [r for r in truth.metadata.get("defects", ()) if r["defect"] in CODE]

    defects = []
    for r in records:
        hits = [
            i
            for i, (f, p) in enumerate(zip(findings, locs, strict=True))
            if matches(f, p, r, local)
        ]
        verdicts = []
        for bay_id in sorted(defect_bays(local, r)):
            cover = _covering(rbays, local.bay(bay_id))
            states = [bay_status.get(b.id, {}).get("status") for b in cover]
            verdicts.append(
                {"truth_bay": bay_id, "report_bays": [b.id for b in cover], "status": states}
            )
        defects.append(
            {
                "defect": r["defect"],
                "bay": r["bay"],
                "lift": r.get("lift"),
                "components": list(r["components"]),
                "value": r.get("value"),
                "found": bool(hits),
                "findings": hits,
                "verdicts": verdicts,
                "safe_violation": any("safe" in v["status"] for v in verdicts),
                "no_report_bay": [v["truth_bay"] for v in verdicts if not v["report_bays"]],
            }
        )

    judged = [i for i, f in enumerate(findings) if f.defect != "not_observed"]
    true_ids = {i for d in defects for i in d["findings"]}
    unmatched = []
    lenient = 0
    for i in judged:
        if i in true_ids:
            lenient += 1
            continue
        near = [r["defect"] for r in records if at_place(locs[i], r, local)]
        lenient += bool(near)
        unmatched.append(_finding_doc(findings[i]) | {"at_defect": near})

    hidden = []
    for bay_id in local.metadata.get("sheeted_bays", ()):
        bay = local.bay(bay_id)
        cover = _covering(rbays, bay)
        states = [bay_status.get(b.id, {}).get("status") for b in cover]
        inside = [i for i, p in enumerate(locs) if _in_rect(p, bay, HIDDEN_MARGIN)]
        unseen = [i for i in inside if findings[i].defect == "not_observed"]
        missing = [
            _finding_doc(findings[i]) for i in inside if findings[i].defect.startswith("missing_")
        ]
        hidden.append(
            {
                "truth_bay": bay_id,
                "report_bays": [b.id for b in cover],
                "status": states,
                "not_observed_findings": len(unseen),
                "reported_not_observed": "not_observed" in states or bool(unseen),
                "judged_safe": "safe" in states,
                "missing_findings": missing,
                "ok": ("not_observed" in states or bool(unseen))
                and "safe" not in states
                and not missing,
            }
        )

    critical = [_finding_doc(f) for f in findings if f.severity is Severity.CRITICAL]
    return {
        "defects": defects,
        "n_findings": len(judged),
        "n_true": len(true_ids),
        "n_true_lenient": lenient,
        "n_not_observed": len(findings) - len(judged),
        "unmatched": unmatched,
        "violations": sum(d["safe_violation"] for d in defects),
        "clean": not records,
        "critical": len(critical),
        "critical_findings": critical if not records else [],
        "hidden": hidden,
    }


def truth_check(truth: ScaffoldModel) -> dict[str, Any]:
    """The rules run on the truth model itself (levelled frame), scored the same way."""
    from scaffscan.rules import DEFAULT_PACK, check_rules, load_rules

    to_local = local_frame(truth)
    local = truth.transformed(to_local)
    a = check_rules(local, load_rules(DEFAULT_PACK), wall=0.0, ground_z=0.0)
    back = to_local.inverse()
    moved = [
        replace(f, location=back.apply(np.asarray(f.location)[None, :])[0]) for f in a.findings
    ]
    status = a.status_dict()
    return score_site(truth, moved, report_bays=truth.bays, status=status)


# ---------------------------------------------------------------- child processes


def _simulate_to(spec: dict[str, Any], folder: str, stations_from: str | None = None) -> None:
    """Child 1: simulate, write the blind cloud and the truth. With ``stations_from``, a TLS
    scan is written as a scanner's files carry its stations instead: ``e57``, one scan a
    station with its pose; ``las``, ``point_source_id`` per point and the poses file beside."""
    site = SiteSpec.from_dict(spec)
    t0 = time.perf_counter()
    scan = site.simulate()
    seconds = time.perf_counter() - t0
    cloud = scan.cloud.without_fields(*(f for f in HIDDEN_FIELDS if f in scan.cloud))
    d = Path(folder)
    heads = scan.truth.metadata.get("stations")
    if stations_from and heads and "station" in cloud:
        from scaffscan.io import write_cloud
        from scaffscan.pipeline import poses_path_for, write_poses

        if stations_from == "e57":
            write_cloud(cloud, d / "scan.e57", stations=heads)
        else:
            ids = np.asarray(cloud["station"]).astype(np.uint16)
            las = d / "scan.laz"
            write_cloud(cloud.without_fields("station").with_fields(point_source_id=ids), las)
            write_poses(heads, poses_path_for(las))
    else:
        np.savez(d / "cloud.npz", xyz=cloud.xyz, **dict(cloud.fields))
    (d / "truth.json").write_text(json.dumps(Report(model=scan.truth).to_dict()))
    (d / "simulated.json").write_text(
        json.dumps({"simulate_seconds": seconds, "points": len(cloud)})
    )


def _inspect_in(folder: str) -> None:
    """Child 2: load the cloud, inspect it with the default rules (timed), write the report."""
    from scaffscan.cloud import PointCloud
    from scaffscan.pipeline import inspect

    d = Path(folder)
    try:
        files = [d / "scan.e57", d / "scan.laz"]
        t0 = time.perf_counter()
        if any(f.exists() for f in files):  # the stations the file carries, as inspect reads
            from scaffscan.io import read_cloud
            from scaffscan.pipeline import resolve_stations

            path = next(f for f in files if f.exists())
            cloud, src = resolve_stations(path, read_cloud(path))
            t0 = time.perf_counter()
            report = inspect(cloud, stations=src)
        else:
            with np.load(d / "cloud.npz") as z:
                arrays = {k: z[k] for k in z.files}
            xyz = arrays.pop("xyz")
            cloud = PointCloud(xyz, fields=arrays, copy=False)
            t0 = time.perf_counter()
            report = inspect(cloud)
        seconds = time.perf_counter() - t0
        (d / "report.json").write_text(json.dumps(report.to_dict()))
        import scaffscan

        doc: dict[str, Any] = {
            "ok": True,
            "inspect_seconds": seconds,
            "package": scaffscan.__file__,
        }
    except Exception as exc:
        doc = {
            "ok": False,
            "error": f"{type(exc).__name__}: {exc}",
            "trace": traceback.format_exc(),
        }
    (d / "inspected.json").write_text(json.dumps(doc))


def _run_child(target: Callable[..., None], *args: Any) -> int:
    ctx = mp.get_context("spawn")
    p = ctx.Process(target=target, args=args)
    p.start()
    p.join()
    return int(p.exitcode or 0)


def run_site(
    site: SiteSpec,
    *,
    in_process: bool = False,
    save: Path | None = None,
    stations_from: str | None = None,
) -> dict[str, Any]:
    """Simulate, inspect and score one site; returns its JSON record.

    With ``save``, the truth, the report and the timings go to ``save/<site name>/`` (for
    ``--rescore``).
    """
    rec: dict[str, Any] = {"site": site.to_dict()}
    with tempfile.TemporaryDirectory(prefix=f"bench-rules-{site.name}-") as tmp:
        d = Path(tmp)
        if in_process:
            _simulate_to(site.to_dict(), tmp, stations_from)
            _inspect_in(tmp)
        else:
            code = _run_child(_simulate_to, site.to_dict(), tmp, stations_from)
            if code != 0 or not (d / "simulated.json").exists():
                return rec | {"ok": False, "error": f"simulation child exited with {code}"}
            code = _run_child(_inspect_in, tmp)
            if not (d / "inspected.json").exists():
                return rec | {"ok": False, "error": f"inspection child exited with {code}"}
        res: dict[str, Any] = json.loads((d / "inspected.json").read_text())
        rec |= json.loads((d / "simulated.json").read_text())
        if not res["ok"]:
            return rec | res
        if save is not None:
            keep = save / site.name
            keep.mkdir(parents=True, exist_ok=True)
            for name in ("truth.json", "report.json", "simulated.json", "inspected.json"):
                (keep / name).write_bytes((d / name).read_bytes())
        return score_folder(rec | res, d)


def score_folder(rec: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Score the ``truth.json`` and ``report.json`` in ``folder`` into the site record."""
    truth = Report.from_dict(json.loads((folder / "truth.json").read_text())).model
    doc = json.loads((folder / "report.json").read_text())
    report = Report.from_dict(doc)
    score = score_site(
        truth, report.findings, report_bays=report.model.bays, status=doc.get("status")
    )
    return rec | {
        "ok": True,
        "n_report_bays": len(report.model.bays),
        "n_truth_bays": len(truth.bays),
        "status_summary": (doc.get("status") or {}).get("summary"),
        "rules_pack": (doc.get("rules") or {}).get("pack"),
        "score": score,
        "truth_check": _control_summary(truth_check(truth)),
    }


def rescore_site(site: SiteSpec, folder: Path) -> dict[str, Any]:
    """A site's record from a ``--save`` folder, without simulating or inspecting again."""
    d = folder / site.name
    if not (d / "report.json").exists():
        return {"site": site.to_dict(), "ok": False, "error": f"no saved report in {d}"}
    rec = {"site": site.to_dict()} | json.loads((d / "simulated.json").read_text())
    return score_folder(rec | json.loads((d / "inspected.json").read_text()), d)


def _control_summary(score: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "found": {d["defect"] + "@" + d["bay"]: d["found"] for d in score["defects"]},
        "n_findings": score["n_findings"],
        "n_true": score["n_true"],
        "unmatched": score["unmatched"],
        "violations": score["violations"],
    }


# ---------------------------------------------------------------- pooling and targets


def _ratio(a: float, b: float) -> float | None:
    return a / b if b > 0 else None


def pool(records: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Pool the scores of sites (of one scanner, or all)."""
    recs = [r for r in records if r.get("ok")]
    recall: dict[str, dict[str, Any]] = {}
    for name in RULE_DEFECTS:
        ds = [d for r in recs for d in r["score"]["defects"] if d["defect"] == name]
        found = sum(d["found"] for d in ds)
        recall[name] = {"injected": len(ds), "found": found, "recall": _ratio(found, len(ds))}
    n = sum(r["score"]["n_findings"] for r in recs)
    t = sum(r["score"]["n_true"] for r in recs)
    lt = sum(r["score"]["n_true_lenient"] for r in recs)
    clean = [r for r in recs if r["score"]["clean"]]
    hidden = [h for r in recs for h in r["score"]["hidden"]]
    by_code: dict[str, int] = {}
    for r in recs:
        for u in r["score"]["unmatched"]:
            by_code[u["defect"]] = by_code.get(u["defect"], 0) + 1
    return {
        "sites": len(recs),
        "recall": recall,
        "findings": n,
        "true": t,
        "precision": _ratio(t, n),
        "precision_lenient": _ratio(lt, n),
        "unmatched_by_code": dict(sorted(by_code.items(), key=lambda kv: -kv[1])),
        "not_observed": sum(r["score"]["n_not_observed"] for r in recs),
        "violations": sum(r["score"]["violations"] for r in recs),
        "defect_bays_without_report_bay": sum(
            len(d["no_report_bay"]) for r in recs for d in r["score"]["defects"]
        ),
        "clean_sites": len(clean),
        "clean_critical": sum(r["score"]["critical"] for r in clean),
        "hidden_bays": len(hidden),
        "hidden_ok": sum(h["ok"] for h in hidden),
        "hidden_judged_safe": sum(h["judged_safe"] for h in hidden),
        "inspect_seconds": sum(r["inspect_seconds"] for r in recs),
    }


def _check(name: str, value: float | None, limit: float, *, at_least: bool) -> dict[str, Any]:
    met = value is not None and (value >= limit if at_least else value <= limit)
    return {"target": name, "value": value, "limit": limit, "at_least": at_least, "met": met}


def check_targets(pooled: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The targets against the pooled figures (per scanner, and overall)."""
    out = []
    for scanner in ("tls", "slam"):
        p = pooled.get(scanner)
        if p is None:
            continue
        for name, r in p["recall"].items():
            if r["injected"]:
                out.append(
                    _check(f"{scanner} recall {name}", r["recall"], RECALL_TARGET, at_least=True)
                )
        if p["findings"]:
            out.append(
                _check(f"{scanner} precision", p["precision"], PRECISION_TARGET, at_least=True)
            )
    p = pooled.get("all")
    if p is not None:
        if p["findings"]:
            out.append(_check("precision overall", p["precision"], PRECISION_TARGET, at_least=True))
        out.append(_check("defect bays judged safe", p["violations"], 0, at_least=False))
        if p["clean_sites"]:
            out.append(
                _check("critical findings on clean sites", p["clean_critical"], 0, at_least=False)
            )
        if p["hidden_bays"]:
            out.append(
                _check(
                    "hidden bays not_observed (never safe, never missing)",
                    p["hidden_ok"] / p["hidden_bays"],
                    1.0,
                    at_least=True,
                )
            )
    return out


# ---------------------------------------------------------------- printing


def _f(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def site_line(rec: Mapping[str, Any]) -> str:
    s = rec["site"]
    head = f"{s['name']:<26} {s['scanner']:<4} {s['n_bays']}x{s['n_lifts']}"
    if not rec.get("ok"):
        return f"{head}  FAILED: {rec.get('error')}"
    sc = rec["score"]
    found = " ".join(
        f"{d['defect']}{'+' if d['found'] else '-'}{'!' if d['safe_violation'] else ''}"
        for d in sc["defects"]
    )
    hid = "".join(f" hidden {h['truth_bay']} {'ok' if h['ok'] else 'FAIL'}" for h in sc["hidden"])
    return (
        f"{head} {rec['points'] / 1e6:5.2f}M pts {rec['inspect_seconds']:6.1f} s  "
        f"bays {rec['n_report_bays']}/{rec['n_truth_bays']}  findings {sc['n_findings']} "
        f"true {sc['n_true']} not_obs {sc['n_not_observed']} crit {sc['critical']}  "
        f"[{found or 'clean'}]{hid}"
    )


def summary_line(pooled: Mapping[str, Any], targets: Sequence[Mapping[str, Any]], n: int) -> str:
    parts = [f"bench_rules: {n} sites"]
    for scanner in ("tls", "slam"):
        p = pooled.get(scanner)
        if p is None:
            continue
        rec = " ".join(
            f"{k.split('_', 1)[-1] if k.startswith('missing_') else k.split('_')[0]} "
            f"{r['found']}/{r['injected']}"
            for k, r in p["recall"].items()
            if r["injected"]
        )
        parts.append(f"{scanner}: recall {rec or '-'}, precision {_f(p['precision'])}")
    a = pooled.get("all")
    if a is not None:
        parts.append(
            f"precision {_f(a['precision'])} (lenient {_f(a['precision_lenient'])}), "
            f"safe-with-defect {a['violations']}, clean criticals {a['clean_critical']}, "
            f"hidden ok {a['hidden_ok']}/{a['hidden_bays']}"
        )
    met = sum(t["met"] for t in targets)
    parts.append(f"targets met {met}/{len(targets)}")
    return "; ".join(parts)


def markdown(
    pooled: Mapping[str, Any], targets: Sequence[Mapping[str, Any]], records: Sequence[Any]
) -> str:
    scanners = [s for s in ("tls", "slam") if s in pooled]
    lines = [
        "| metric | target | " + " | ".join(scanners) + " |",
        "| --- | --- | " + " | ".join("---" for _ in scanners) + " |",
    ]
    for name in RULE_DEFECTS:
        cells = []
        for s in scanners:
            r = pooled[s]["recall"][name]
            cells.append(f"{r['found']}/{r['injected']}" if r["injected"] else "-")
        lines.append(f"| recall {name} | 100 % | " + " | ".join(cells) + " |")
    lines.append(
        f"| precision (not_observed excluded) | ≥ {PRECISION_TARGET:.0%} | "
        + " | ".join(
            f"{_f(pooled[s]['precision'])} ({pooled[s]['true']}/{pooled[s]['findings']})"
            for s in scanners
        )
        + " |"
    )
    lines.append(
        "| precision, consequences at a defect counted true | - | "
        + " | ".join(_f(pooled[s]["precision_lenient"]) for s in scanners)
        + " |"
    )
    lines.append(
        "| defect bays judged safe | 0 | "
        + " | ".join(str(pooled[s]["violations"]) for s in scanners)
        + " |"
    )
    lines.append(
        "| defect bays with no report bay (not judged at all) | - | "
        + " | ".join(str(pooled[s]["defect_bays_without_report_bay"]) for s in scanners)
        + " |"
    )
    lines.append(
        "| critical findings on clean sites | 0 | "
        + " | ".join(
            f"{pooled[s]['clean_critical']} ({pooled[s]['clean_sites']} sites)" for s in scanners
        )
        + " |"
    )
    lines.append(
        "| hidden bays not_observed, not safe, no missing_* | all | "
        + " | ".join(f"{pooled[s]['hidden_ok']}/{pooled[s]['hidden_bays']}" for s in scanners)
        + " |"
    )
    lines.append(
        "| not_observed findings | - | "
        + " | ".join(str(pooled[s]["not_observed"]) for s in scanners)
        + " |"
    )
    lines.append(
        "| unmatched findings by code | - | "
        + " | ".join(
            ", ".join(f"{k} {v}" for k, v in pooled[s]["unmatched_by_code"].items()) or "-"
            for s in scanners
        )
        + " |"
    )
    lines.append(
        "| inspect seconds, total | - | "
        + " | ".join(f"{pooled[s]['inspect_seconds']:.0f}" for s in scanners)
        + " |"
    )
    lines += [
        "",
        "| site | scanner | bays×lifts | points | inspect s | defects found | "
        "findings (true) | unmatched |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in records:
        s = r["site"]
        if not r.get("ok"):
            lines.append(f"| {s['name']} | {s['scanner']} | | | | FAILED: {r.get('error')} | | |")
            continue
        sc = r["score"]
        found = (
            ", ".join(f"{d['defect']} {'✓' if d['found'] else '✗'}" for d in sc["defects"])
            or "clean"
        )
        um = ", ".join(sorted({u["rule"] for u in sc["unmatched"]})) or "-"
        lines.append(
            f"| {s['name']} | {s['scanner']} | {s['n_bays']}×{s['n_lifts']} | "
            f"{r['points'] / 1e6:.2f}M | {r['inspect_seconds']:.1f} | {found} | "
            f"{sc['n_findings']} ({sc['n_true']}) | {um} |"
        )
    missed = [t["target"] for t in targets if not t["met"]]
    lines.append("")
    lines.append(
        f"Targets met: {len(targets) - len(missed)}/{len(targets)}"
        + (f"; missed: {', '.join(missed)}." if missed else ".")
    )
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- the code measured


def snapshot_src() -> Path:
    """Copy ``src/scaffscan`` to a temporary folder and put it first on ``sys.path``.

    Each site's children import the package afresh (spawn passes them this ``sys.path``), so
    without a snapshot a src file edited during the run would change the code that later
    sites are measured with. Returns the folder (it holds ``scaffscan/``).
    """
    import shutil

    folder = Path(tempfile.mkdtemp(prefix="bench-rules-src-"))
    shutil.copytree(SRC, folder / "scaffscan", ignore=shutil.ignore_patterns("__pycache__"))
    sys.path.insert(0, str(folder))
    return folder


# ---------------------------------------------------------------- main


def _header() -> str:
    """The report's opening: what it measures, the command, machine, date and commit."""
    return report_header(
        "Safety rules",
        (
            "Simulated sites with injected defects (terrestrial and SLAM, 3-5 bays, 1-3 lifts, "
            "yaw, tilt and site-grid offsets, clean sites, sheeted bays), inspected blind with "
            "the `en` pack and scored against the injected defects."
        ),
        command=command_line("bench_rules.py", sys.argv[1:]),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--sites", help="comma-separated site names (default: all)")
    ap.add_argument("--quick", action="store_true", help="the quick subset only")
    ap.add_argument("--in-process", action="store_true", help="no child processes (debugging)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for the JSON and markdown")
    ap.add_argument("--save", help="keep each site's truth and report in this folder")
    ap.add_argument("--rescore", help="score the reports kept by --save in this folder again")
    ap.add_argument(
        "--live", action="store_true", help="no src snapshot: children import the live src"
    )
    ap.add_argument(
        "--stations-from",
        choices=("e57", "las"),
        help="write each TLS scan as E57 (scan poses) or LAS (point_source_id and the poses "
        "file) and inspect it with the stations the file carries, no stations file",
    )
    ap.add_argument(
        "--seed-offset",
        type=int,
        default=0,
        help="add this to every site's seed: held-out scenes (other draws of every defect)",
    )
    args = ap.parse_args(argv)

    chosen = list(SITES)
    if args.sites:
        names = [n.strip() for n in args.sites.split(",") if n.strip()]
        unknown = [n for n in names if n not in BY_NAME]
        if unknown:
            print(
                f"bench_rules: unknown site {unknown[0]!r}; known: {', '.join(BY_NAME)}",
                file=sys.stderr,
            )
            return 2
        chosen = [BY_NAME[n] for n in names]
    if args.quick:
        chosen = [s for s in chosen if s.quick]
    if args.seed_offset:
        chosen = [replace(s, seed=s.seed + args.seed_offset) for s in chosen]

    snap = None if args.live or args.rescore or args.in_process else snapshot_src()
    src_start = src_state()
    measured = None if snap is None else digest(snap / "scaffscan")
    t0 = time.perf_counter()
    records = []
    for site in chosen:
        if args.rescore:
            rec = rescore_site(site, Path(args.rescore))
        else:
            save = Path(args.save) if args.save else None
            rec = run_site(
                site, in_process=args.in_process, save=save, stations_from=args.stations_from
            )
        records.append(rec)
        print(site_line(rec), flush=True)
    wall = time.perf_counter() - t0
    src_end = src_state()
    live_changed = src_start["digest"] != src_end["digest"]
    changed = live_changed and snap is None
    if snap is not None:
        import shutil

        shutil.rmtree(snap, ignore_errors=True)
    pooled: dict[str, Any] = {}
    for scanner in ("tls", "slam"):
        mine = [r for r in records if r.get("ok") and r["site"]["scanner"] == scanner]
        if mine:
            pooled[scanner] = pool(mine)
    if any(r.get("ok") for r in records):
        pooled["all"] = pool(records)
    targets = check_targets(pooled)
    failed = [r["site"]["name"] for r in records if not r.get("ok")]
    result = {
        "benchmark": "bench_rules",
        "matching": {
            "lift_dz_m": LIFT_DZ,
            "plan_margin_m": PLAN_MARGIN,
            "brace_bay_lengths": BRACE_BAYS,
            "upright_dist_m": UPRIGHT_DIST,
        },
        "pooled": pooled,
        "targets": targets,
        "failed_sites": failed,
        "wall_seconds": wall,
        "src": {
            "start": src_start,
            "end": src_end,
            "snapshot_digest": measured,
            "measured": "snapshot of src at the start" if snap is not None else "live src",
            "live_src_changed_during_run": live_changed,
            "measured_code_changed_during_run": changed,
        },
        "rescored_from": args.rescore,
        "stations_from": args.stations_from,
        "seed_offset": args.seed_offset,
        "sites": records,
        "machine": {"python": platform.python_version(), "cpus": _cpus()},
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench_rules_quick" if args.quick or args.sites else "bench_rules"
    if args.stations_from:
        stem += f"_{args.stations_from}"
    if args.seed_offset:
        stem += f"_heldout{args.seed_offset}"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2, default=json_default) + "\n")
    md = markdown(pooled, targets, records)
    md += f"\nsrc {src_start['commit'] and src_start['commit'][:10]} digest {src_start['digest']}"
    if src_start["uncommitted"]:
        md += f" (uncommitted: {', '.join(src_start['uncommitted'])})"
    md += " (snapshot taken at the start)" if snap is not None else ""
    md += "; the measured src changed during the run.\n" if changed else ".\n"
    (out / f"{stem}.md").write_text(_header() + md)
    warn = "; WARNING: src changed during the run" if changed else ""
    print(summary_line(pooled, targets, len(records)) + f"; wall {wall:.0f} s{warn}")
    if failed:
        return 1
    return 0 if all(t["met"] for t in targets) else 1


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    raise SystemExit(main())
