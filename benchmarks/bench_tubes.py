"""Tube detection benchmark: per-kind recall / precision, axis, diameter and length errors.

Scans (3 bays x 2 lifts with a stair bay, ``build_site(rng=1)``):

- ``tls_2mm``: TLS 0.12 degrees, 2 mm range noise;
- ``tls_sparse``: TLS 0.25 degrees;
- ``slam_15mm``: SLAM 0.4 degrees, 15 mm range noise, two passes with drift;
- ``tls_placed``: TLS 0.15 degrees placed in site-grid coordinates with a 30 degree yaw and a
  2 degree tilt (levelled by :func:`level_cloud`, tubes mapped back through ``to_input``);

and the speed target: ``big`` (6 bays x 3 lifts, TLS 0.0699 degrees, about 10M points), timing
``level_cloud`` and ``detect_tubes``.

A truth tube counts when the detector's input holds at least 150 of its points; it is found when
a detected tube lies within 5 degrees, its axis passes within 3 cm of the truth midpoint
(perpendicular to the truth axis) and the two overlap by at least half the shorter. A detected
tube is a true positive when it finds some truth tube (any number of points); its kind is that
truth's. Groups: ``upright``; ``horizontal`` (ledger, transom, guardrail); ``brace`` (brace,
raker).

Run: ``python benchmarks/bench_tubes.py [--quick]`` (``--quick`` skips the 10M-point scan).
Writes ``benchmarks/results/bench_tubes.json`` and prints one summary line last.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.detect import TubeFit, detect_tubes, level_cloud
from scaffscan.geometry import RigidTransform
from scaffscan.model import TUBE_KINDS, ScaffoldModel, Tube
from scaffscan.synth import build_site, generate_scaffold, placement, scan_slam, scan_tls

GROUPS = {
    "upright": ("upright",),
    "horizontal": ("ledger", "transom", "guardrail"),
    "brace": ("brace", "raker"),
}
MIN_POINTS = 150
ANGLE_DEG = 5.0
OFFSET = 0.03
OVERLAP = 0.5


def _match_matrix(
    det: list[Tube], tru: list[Tube]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ok (nd, nt), position error, |diameter error| and |length error| per pair."""
    ds = np.array([t.start for t in det]).reshape(-1, 3)
    de = np.array([t.end for t in det]).reshape(-1, 3)
    ts = np.array([t.start for t in tru])
    te = np.array([t.end for t in tru])
    ud = (de - ds) / np.maximum(np.linalg.norm(de - ds, axis=1, keepdims=True), 1e-12)
    lt = np.linalg.norm(te - ts, axis=1)
    ut = (te - ts) / lt[:, None]
    cos = np.clip(np.abs(ud @ ut.T), 0, 1)
    angle = np.degrees(np.arccos(cos))
    mt = (ts + te) / 2
    # distance of the truth midpoint from the detected axis (line)
    w = mt[None, :, :] - ds[:, None, :]
    along = np.einsum("ijk,ik->ij", w, ud)
    pos = np.linalg.norm(w - along[..., None] * ud[:, None, :], axis=2)
    a = np.einsum("ijk,jk->ij", ds[:, None, :] - ts[None], ut)
    b = np.einsum("ijk,jk->ij", de[:, None, :] - ts[None], ut)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    inter = np.clip(np.minimum(hi, lt[None]) - np.maximum(lo, 0.0), 0, None)
    overlap = inter / np.maximum(np.minimum(hi - lo, lt[None]), 1e-12)
    ok = (angle <= ANGLE_DEG) & (pos <= OFFSET) & (overlap >= OVERLAP)
    dd = np.abs(np.array([t.diameter for t in det])[:, None] - np.array([t.diameter for t in tru]))
    dl = np.abs((hi - lo) - lt[None])
    return ok, pos, dd, dl


def score(
    truth: ScaffoldModel, cloud: PointCloud, fits: list[TubeFit], to_cloud: RigidTransform
) -> dict[str, Any]:
    """Recall, precision and errors of ``fits`` (in ``cloud``'s frame) against ``truth``.

    ``to_cloud`` maps truth coordinates to the frame of ``cloud`` and ``fits``; ``cloud`` must
    carry the simulator's ``component`` field.
    """
    comps = [c for c in truth.components if c.kind in TUBE_KINDS]
    idx = [truth.components.index(c) for c in comps]
    tru = []
    for c in comps:
        assert isinstance(c.shape, Tube)
        s, e = to_cloud.apply(c.shape.axis)
        tru.append(Tube(s, e, diameter=c.shape.diameter))
    comp = np.asarray(cloud["component"])
    counts = np.bincount(comp[comp >= 0], minlength=len(truth.components))
    npts = counts[np.array(idx, dtype=np.int64)]
    det = [f.tube for f in fits]
    kinds = [c.kind.value for c in comps]
    out: dict[str, Any] = {"n_detected": len(det)}
    if det:
        ok, pos, dd, dl = _match_matrix(det, tru)
    else:
        ok = np.zeros((0, len(tru)), bool)
        pos = dd = dl = np.zeros((0, len(tru)))
    observable = npts >= MIN_POINTS
    found = ok.any(axis=0)
    # one-to-one errors: each observable truth with its closest matching detection
    errs: dict[str, list[float]] = {"axis": [], "diameter": [], "length": []}
    for j in np.flatnonzero(observable & found):
        i = int(np.argmin(np.where(ok[:, j], pos[:, j], np.inf)))
        errs["axis"].append(float(pos[i, j]))
        errs["diameter"].append(float(dd[i, j]))
        if ok[i].sum() == 1:  # a detection that spans one truth tube only
            errs["length"].append(float(dl[i, j]))
    tp_det = ok.any(axis=1)
    det_kind = []
    for i in range(len(det)):
        if tp_det[i]:
            j = int(np.argmin(np.where(ok[i], pos[i], np.inf)))
            det_kind.append(kinds[j])
        else:
            on = cloud["component"][fits[i].point_index]
            on = on[on >= 0]
            det_kind.append(
                truth.components[int(np.bincount(on).argmax())].kind.value
                if len(on) and (len(on) / max(fits[i].n_points, 1)) > 0.5
                else "background"
            )
    per_kind: dict[str, Any] = {}
    for kind in sorted({*kinds}):
        sel = np.array([k == kind for k in kinds]) & observable
        dsel = np.array([k == kind for k in det_kind], bool)
        per_kind[kind] = {
            "truth": int(sel.sum()),
            "found": int((found & sel).sum()),
            "detected": int(dsel.sum()),
            "fp": int((dsel & ~tp_det).sum()),
        }
    groups: dict[str, Any] = {}
    for g, members in GROUPS.items():
        t = sum(per_kind.get(k, {}).get("truth", 0) for k in members)
        f = sum(per_kind.get(k, {}).get("found", 0) for k in members)
        fp = sum(per_kind.get(k, {}).get("fp", 0) for k in members)
        nd = sum(per_kind.get(k, {}).get("detected", 0) for k in members)
        rec = f / t if t else 1.0
        prec = (nd - fp) / nd if nd else 1.0
        f1 = 2 * rec * prec / (rec + prec) if rec + prec else 0.0
        groups[g] = {"recall": rec, "precision": prec, "f1": f1, "truth": t, "fp": fp}
    out["per_kind"] = per_kind
    out["groups"] = groups
    out["fp_background"] = int(sum(1 for k in det_kind if k == "background"))
    out["fp_other"] = [
        det_kind[i] for i in range(len(det)) if not tp_det[i] and det_kind[i] not in kinds
    ]
    out["fp_total"] = int((~tp_det).sum())
    out["precision_all"] = float(tp_det.mean()) if len(det) else 1.0
    out["mean_axis_error"] = float(np.mean(errs["axis"])) if errs["axis"] else float("nan")
    out["mean_diameter_error"] = (
        float(np.mean(errs["diameter"])) if errs["diameter"] else float("nan")
    )
    out["mean_length_error"] = float(np.mean(errs["length"])) if errs["length"] else float("nan")
    return out


def show(res: dict[str, Any]) -> None:
    """Print one scan's figures."""
    for kind, v in res["per_kind"].items():
        print(f"  {kind:10s} found {v['found']:3d}/{v['truth']:3d}  fp {v['fp']}")
    for g, v in res["groups"].items():
        print(
            f"  [{g:10s}] recall {v['recall']:.3f} precision {v['precision']:.3f} F1 {v['f1']:.3f}"
        )
    print(
        f"  precision (all fits) {res['precision_all']:.3f}; fp total {res['fp_total']} "
        f"(background {res['fp_background']}, "
        f"other {res['fp_other']}); axis {1000 * res['mean_axis_error']:.1f} mm, "
        f"diameter {1000 * res['mean_diameter_error']:.1f} mm, "
        f"length {1000 * res['mean_length_error']:.1f} mm"
    )


def _scan(name: str) -> tuple[ScaffoldModel, PointCloud, RigidTransform]:
    """A named scan: the truth, the cloud, the transform from truth frame to cloud frame."""
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)
    site = build_site(model, rng=1)
    ident = RigidTransform.identity()
    if name == "tls_2mm":
        return site.model, scan_tls(site, angular_resolution_deg=0.12, rng=1), ident
    if name == "tls_sparse":
        return site.model, scan_tls(site, angular_resolution_deg=0.25, rng=1), ident
    if name == "slam_15mm":
        return site.model, scan_slam(site, horizontal_resolution_deg=0.4, rng=1), ident
    if name == "tls_placed":
        c = scan_tls(site, angular_resolution_deg=0.15, rng=1)
        t = placement(yaw_deg=30, tilt_deg=2.0, tilt_azimuth_deg=40, offset=(835000, 817000, 35))
        return site.model, c.transformed(t), t
    raise ValueError(name)


def run_scan(name: str) -> dict[str, Any]:
    truth, cloud, to_cloud = _scan(name)
    t0 = time.perf_counter()
    lev = level_cloud(cloud)
    t1 = time.perf_counter()
    sc = lev.cloud.select(lev.masks["scaffold"])
    fits = detect_tubes(sc, rng=0)
    t2 = time.perf_counter()
    if name == "tls_placed":  # compare in the input frame: fits mapped back through to_input
        back = PointCloud(lev.to_input.apply(sc.xyz), fields={"component": sc["component"]})
        fits = [
            TubeFit(
                tube=Tube(
                    lev.to_input.apply(f.tube.start[None])[0],
                    lev.to_input.apply(f.tube.end[None])[0],
                    diameter=f.tube.diameter,
                    straightness=f.tube.straightness,
                ),
                point_index=f.point_index,
                rms=f.rms,
                n_slices=f.n_slices,
                n_valid_slices=f.n_valid_slices,
            )
            for f in fits
        ]
        res = score(truth, back, fits, to_cloud)
    else:
        res = score(truth, sc, fits, lev.to_input.inverse() @ to_cloud)
    res.update(
        n_points=len(cloud),
        n_scaffold=len(sc),
        level_s=t1 - t0,
        tubes_s=t2 - t1,
    )
    return res


def run_big() -> dict[str, Any]:
    model = generate_scaffold(n_bays=6, n_lifts=3, stair=True, rng=0)
    site = build_site(model, rng=0)
    cloud = scan_tls(site, angular_resolution_deg=0.0699, rng=0)
    t0 = time.perf_counter()
    lev = level_cloud(cloud)
    t1 = time.perf_counter()
    sc = lev.cloud.select(lev.masks["scaffold"])
    fits = detect_tubes(sc, rng=0)
    t2 = time.perf_counter()
    res = score(site.model, sc, fits, lev.to_input.inverse())
    res.update(n_points=len(cloud), n_scaffold=len(sc), level_s=t1 - t0, tubes_s=t2 - t1)
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the 10M-point speed scan")
    ap.add_argument("--scans", nargs="*", default=None, help="only these scans")
    args = ap.parse_args()
    names = args.scans or ["tls_2mm", "tls_sparse", "slam_15mm", "tls_placed"]
    results: dict[str, Any] = {}
    for name in names:
        r = run_scan(name)
        results[name] = r
        print(
            f"{name}: {r['n_points']} points ({r['n_scaffold']} scaffold), "
            f"level {r['level_s']:.1f} s, tubes {r['tubes_s']:.1f} s, {r['n_detected']} tubes"
        )
        show(r)
    if not args.quick:
        r = run_big()
        results["big"] = r
        print(
            f"big: {r['n_points']} points ({r['n_scaffold']} scaffold), "
            f"level {r['level_s']:.1f} s, tubes {r['tubes_s']:.1f} s"
        )
        show(r)
    out = Path(__file__).parent / "results" / "bench_tubes.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=1, default=float))
    parts = []
    for name, r in results.items():
        g = r["groups"]
        parts.append(
            f"{name} F1 u/h/b {g['upright']['f1']:.2f}/{g['horizontal']['f1']:.2f}/"
            f"{g['brace']['f1']:.2f} prec {r['precision_all']:.2f} "
            f"axis {1000 * r['mean_axis_error']:.1f}mm"
        )
    if "big" in results:
        parts.append(f"big {results['big']['level_s'] + results['big']['tubes_s']:.1f}s")
    print("bench_tubes: " + "; ".join(parts))


if __name__ == "__main__":
    main()
