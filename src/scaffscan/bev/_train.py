"""Training the unit classifier on simulated units (``scaffscan train-bev``).

Sites are generated from the seed (:func:`scaffscan.synth.generate_scaffold`, one-bay towers
to 6-bay runs, 1 to 3 lifts, a stair bay on most), given the study's unsafe classes (platforms
removed with the defect injector, the stair flights removed) and other defects of the injector
that leave every deck in place, built with clutter and people and sometimes a sheeted bay, and
mapped three ways in turn: points sampled on the surfaces (no shadows), a SLAM walk and TLS
stations (the simulator's ray-cast scanners). Some maps are cut across the run (a partial
map); each is turned to a random yaw. Every lift of every bay left on the map gives a crop
(:func:`scaffscan.bev.lift_crops`, the truth corners and levels jittered by a few centimetres)
and a label read off the truth and the map:

- a platform on the truth lift whose own points cover ``DECK_SEEN`` of the bay's cells: deck
  (under ``UNSEEN`` of them: not observed);
- the stair bay's flight below the lift with points over ``STAIR_SEEN`` of the cells: stair
  (under half that: not observed);
- no platform (nor flight) on the truth lift, the bay's frame seen over ``frame_seen`` of its
  outline there (as the geometric judgement requires): missing (under ``UNSEEN``: not observed);
- between the bounds: left out (no label is sure there).

Training adds flips (a bay's crop is the same bay turned half round) and blind spots: a random
rectangle of the crop emptied, the label then ``not_observed`` where it covers over
``BLIND_UNSEEN`` of the bay. The network is three 3 x 3 convolutions (16, 32, 32 channels,
ReLU, two 2 x 2 max-pools), global mean and max pooling and a linear layer: about 15 000
weights. It is trained with Adam on a class-weighted cross entropy, on the CPU, every random
draw from the seed, and exported to ONNX for :class:`scaffscan.bev.UnitClassifier`.

Needs the ``train`` extra (``pip install scaffscan[train]``: torch, onnx).
"""

from __future__ import annotations

import contextlib
import io
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.bev._classify import LIFT_CLASSES
from scaffscan.bev._crops import CROP_MARGIN, CROP_SHAPE, N_CHANNELS, lift_crops
from scaffscan.bev._draw import write_atomic
from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import _slice_mask, render_bev
from scaffscan.bev._units import Unit, _closed, _segments_seen, _unit_masks
from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel

__all__ = ["TrainResult", "simulated_lift_crops", "train_unit_classifier"]

DECK_SEEN = 0.85
"""A truth platform is a deck on the map where its points cover this share of the bay's cells."""
STAIR_SEEN = 0.3
"""A truth flight is a stair on the map where its points cover this share of the bay's cells."""
UNSEEN = 0.5
"""Under this share (a deck's cells, a missing deck's frame) the lift is not observed."""
BLIND_UNSEEN = 0.2
"""A blind spot over this share of the bay makes the lift not observed (from a tenth: left out)."""
_CELL = 0.25
"""Cell size the truth coverage is measured in, metres."""
_SAFE_DEFECTS = ("missing_toe_board", "missing_guardrail", "missing_brace")
"""Defects that leave every deck and flight in place (the crop must not read them as missing)."""


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train_unit_classifier` did: the sizes, the accuracy on the sites held back
    from training (every ``validate_every``-th site), per class, and the seconds."""

    out: str
    seed: int
    n_sites: int
    n_train: int
    n_validate: int
    steps: int
    class_counts: dict[str, int]
    validate_accuracy: float | None
    validate_recall: dict[str, float | None] = field(default_factory=dict)
    model_bytes: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ---------------------------------------------------------------------------------- data
def _torch() -> Any:
    try:
        import torch
    except ImportError as e:
        raise MissingDependencyError(
            "scaffscan train-bev needs torch: pip install 'scaffscan[train]'"
        ) from e
    return torch


def _surface_points(site: Any, gen: np.random.Generator) -> tuple[Any, Any]:
    """Points sampled on the site's surfaces near the scaffold, with their component."""
    import trimesh

    mesh = trimesh.Trimesh(site.mesh.vertices, site.mesh.faces, process=False)
    corners = np.vstack([b.corners for b in site.model.bays])
    lo, hi = corners[:, :2].min(0) - 2.0, corners[:, :2].max(0) + 2.0
    centre = mesh.triangles_center[:, :2]
    faces = np.flatnonzero(((centre > lo) & (centre < hi)).all(axis=1))
    sub: Any = mesh.submesh([faces], append=True)
    density = float(gen.uniform(150.0, 600.0))
    pts, fi = trimesh.sample.sample_surface(
        sub, int(sub.area * density), seed=int(gen.integers(2**31))
    )
    comp = site.mesh.face_component[faces][fi]
    pts = np.asarray(pts) + gen.normal(0.0, float(gen.uniform(0.003, 0.012)), pts.shape)
    return pts, np.asarray(comp)


def _simulate(gen: np.random.Generator, mapping: str) -> tuple[Any, Any, ScaffoldModel, set[str]]:
    """One site: its map (n, 3), each point's truth component, the truth model and the bays
    whose stair was removed."""
    from scaffscan.synth import (
        build_site,
        default_stations,
        generate_scaffold,
        inject_defect,
        scan_slam,
        scan_tls,
    )

    n_bays, n_lifts = int(gen.integers(1, 7)), int(gen.integers(1, 4))
    stair = bool(gen.random() < 0.7)
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=stair, rng=gen)
    working = [b.id for b in model.bays if b.stair is None]
    for bay in working:
        for lift in range(1, n_lifts + 1):
            if gen.random() < 0.2:
                model = inject_defect(model, "missing_platform", bay=bay, lift=lift, rng=gen)
    if gen.random() < 0.3:
        with contextlib.suppress(InvalidInputError):  # nothing of that kind left to remove
            model = inject_defect(model, str(gen.choice(_SAFE_DEFECTS)), rng=gen)
    dropped: set[str] = set()
    if stair and gen.random() < 0.3:
        dropped = {b.id for b in model.bays if b.stair is not None}
        model = model.with_components(c for c in model if c.kind.value != "stair")
    ids = [b.id for b in model.bays]
    sheeted = (str(gen.choice(ids)),) if len(ids) > 1 and gen.random() < 0.25 else ()
    site = build_site(model, clutter=True, people=True, rng=gen, sheeted_bays=sheeted)
    if mapping == "surface":
        xyz, comp = _surface_points(site, gen)
    elif mapping == "slam":
        cloud = scan_slam(site, horizontal_resolution_deg=float(gen.uniform(0.5, 0.9)), rng=gen)
        xyz, comp = cloud.xyz, np.asarray(cloud.fields["component"])
    else:
        cloud = scan_tls(
            site,
            stations=default_stations(site),
            angular_resolution_deg=float(gen.uniform(0.15, 0.25)),
            rng=gen,
        )
        xyz, comp = cloud.xyz, np.asarray(cloud.fields["component"])
    if gen.random() < 0.3:  # the map so far: cut across the run
        xs = np.vstack([b.corners for b in site.model.bays])[:, 0]
        x_cut = xs.min() + float(gen.uniform(0.3, 0.9)) * (xs.max() - xs.min())
        keep = xyz[:, 0] < x_cut if gen.random() < 0.5 else xyz[:, 0] > x_cut
        xyz, comp = xyz[keep], comp[keep]
    return xyz, comp, site.model, dropped


def _cover(xy: npt.NDArray[np.float64], unit: Unit, p: BevParams) -> float:
    """Share of the bay's inset cells (about ``_CELL``) holding one of the points ``xy``."""
    o = unit.corners[0]
    a, b = unit.corners[1] - o, unit.corners[3] - o
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    nu, nv = max(round((la - 2 * p.inset) / _CELL), 1), max(round((lb - 2 * p.inset) / _CELL), 1)
    if not len(xy):
        return 0.0
    u = ((xy - o) @ (a / la) - p.inset) / max(la - 2 * p.inset, 1e-6)
    v = ((xy - o) @ (b / lb) - p.inset) / max(lb - 2 * p.inset, 1e-6)
    ok = (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
    cells = np.unique((u[ok] * nu).astype(int) * nv + (v[ok] * nv).astype(int))
    return len(cells) / (nu * nv)


def _site_samples(
    gen: np.random.Generator, mapping: str, p: BevParams, copies: int
) -> tuple[list[npt.NDArray[np.float32]], list[int]]:
    xyz, comp, model, dropped = _simulate(gen, mapping)
    t = RigidTransform.from_yaw_deg(float(gen.uniform(0, 360)), translation=(2.0, -3.0, 0.0))
    xyz = t.apply(xyz)
    if len(xyz) < 100:
        return [], []
    image = render_bev(xyz, params=p)
    occ = _closed(image, p.close_gaps)
    ground = image.ground
    comps = list(model)
    index = {c.id: i for i, c in enumerate(comps)}
    stair_ids = {i for i, c in enumerate(comps) if c.kind.value == "stair"}
    crops: list[npt.NDArray[np.float32]] = []
    labels: list[int] = []
    lo_xy, hi_xy = xyz[:, :2].min(0), xyz[:, :2].max(0)
    for bay in [b for b in model.bays for _ in range(copies)]:
        corners = t.apply(bay.corners)[:, :2]
        centre = corners.mean(axis=0)
        if (centre < lo_xy).any() or (centre > hi_xy).any():
            continue  # the map holds none of it
        unit = Unit(bay.id, corners + gen.normal(0.0, 0.03, (4, 2)))
        masks = _unit_masks(image, unit, p)
        below = ground
        lifts, labs = [], []
        for lf in bay.lifts:
            z = float(lf.z) + float(gen.normal(0.0, 0.04))
            lo, hi = image.slices(z - p.deck_below, z + p.deck_above)
            frame = _segments_seen(occ, _slice_mask(lo, hi), masks)
            label: str | None
            if bay.stair is not None:
                if bay.id in dropped:
                    label = "missing" if frame >= p.frame_seen else None
                    label = "not_observed" if frame < UNSEEN else label
                else:
                    on = np.isin(comp, list(stair_ids)) & (xyz[:, 2] > below) & (xyz[:, 2] < z)
                    c = _cover(xyz[on, :2], unit, p)
                    label = "stair" if c >= STAIR_SEEN else None
                    label = "not_observed" if c < STAIR_SEEN / 2 else label
            elif lf.platform is not None and lf.platform in index:
                c = _cover(xyz[comp == index[lf.platform], :2], unit, p)
                label = "deck" if c >= DECK_SEEN else None
                label = "not_observed" if c < UNSEEN else label
            else:
                label = "missing" if frame >= p.frame_seen else None
                label = "not_observed" if frame < UNSEEN else label
            lifts.append((z, below))
            labs.append(label)
            below = z
        if not lifts:
            continue
        cut = lift_crops(image, unit.corners, lifts, closed=occ, params=p)
        for crop, label in zip(cut, labs, strict=True):
            if label is not None:
                crops.append(crop)
                labels.append(LIFT_CLASSES.index(label))
    return crops, labels


def simulated_lift_crops(
    *,
    n_sites: int,
    rng: int | np.random.Generator = 0,
    scanned: bool = True,
    copies: int = 4,
    params: BevParams | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Labelled crops of ``n_sites`` simulated sites (see the module docstring), ``copies``
    of each bay (its corners and levels jittered anew each time).

    Returns
    -------
    crops : ndarray (n, N_CHANNELS, *CROP_SHAPE) float32
    labels : ndarray (n,) int64
        Index into ``LIFT_CLASSES``.
    site : ndarray (n,) int64
        The site each crop comes from.
    """
    p = params or BevParams()
    gen = np.random.default_rng(rng)
    order = ("surface", "slam", "tls") if scanned else ("surface",)
    xs: list[npt.NDArray[np.float32]] = []
    ys: list[int] = []
    site_of: list[int] = []
    for k in range(n_sites):
        mapping = order[k % len(order)]
        t0 = time.perf_counter()
        crops, labels = _site_samples(
            np.random.default_rng(gen.integers(2**63)), mapping, p, copies
        )
        xs.extend(crops)
        ys.extend(labels)
        site_of.extend([k] * len(labels))
        if progress is not None:
            progress(
                f"site {k + 1}/{n_sites} ({mapping}): {len(labels)} lifts in "
                f"{time.perf_counter() - t0:.1f} s"
            )
    if not xs:
        return (
            np.zeros((0, N_CHANNELS, *CROP_SHAPE), np.float32),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
        )
    return np.stack(xs), np.asarray(ys, np.int64), np.asarray(site_of, np.int64)


# ---------------------------------------------------------------------------------- network
def _network(torch: Any) -> Any:
    nn = torch.nn

    class LiftNet(nn.Module):  # type: ignore[misc, name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.features = nn.Sequential(
                nn.Conv2d(N_CHANNELS, 16, 3, padding=1),
                nn.ReLU(),
                nn.MaxPool2d(2),
                nn.Conv2d(16, 32, 3, padding=1),
                nn.ReLU(),
                nn.MaxPool2d(2),
                nn.Conv2d(32, 32, 3, padding=1),
                nn.ReLU(),
            )
            self.head = nn.Linear(64, len(LIFT_CLASSES))

        def forward(self, x: Any) -> Any:
            f = self.features(x)
            pooled = torch.cat([f.mean(dim=(2, 3)), f.amax(dim=(2, 3))], dim=1)
            return self.head(pooled)

    return LiftNet()


def _interior() -> tuple[slice, slice]:
    """The crop pixels of a typical bay's interior (a 2.07 x 0.73 m bay)."""
    rows, cols = CROP_SHAPE
    r = round(CROP_MARGIN / (0.73 + 2 * CROP_MARGIN) * rows)
    c = round(CROP_MARGIN / (2.07 + 2 * CROP_MARGIN) * cols)
    return slice(r, rows - r), slice(c, cols - c)


def _augment(
    x: npt.NDArray[np.float32], y: npt.NDArray[np.int64], gen: np.random.Generator
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64]]:
    """Flips, and blind spots that relabel (see the module docstring); -1: left out."""
    x = x.copy()
    y = y.copy()
    flip_r = gen.random(len(x)) < 0.5
    flip_c = gen.random(len(x)) < 0.5
    x[flip_r] = x[flip_r, :, ::-1, :]
    x[flip_c] = x[flip_c, :, :, ::-1]
    rows, cols = CROP_SHAPE
    ir, ic = _interior()
    area = (ir.stop - ir.start) * (ic.stop - ic.start)
    unseen = LIFT_CLASSES.index("not_observed")
    for i in np.flatnonzero(gen.random(len(x)) < 0.35):
        h = int(gen.integers(3, rows + 1))
        w = int(gen.integers(4, cols + 1))
        r0 = int(gen.integers(0, rows - h + 1))
        c0 = int(gen.integers(0, cols - w + 1))
        off = gen.random() < 0.3  # off the raster (a map's edge), else a shadow
        x[i, :6, r0 : r0 + h, c0 : c0 + w] = 0.0
        if off:
            x[i, 6, r0 : r0 + h, c0 : c0 + w] = 0.0
        rr = max(0, min(r0 + h, ir.stop) - max(r0, ir.start))
        cc = max(0, min(c0 + w, ic.stop) - max(c0, ic.start))
        share = rr * cc / area
        if share > BLIND_UNSEEN:
            y[i] = unseen
        elif share > 0.1 and y[i] != unseen:
            y[i] = -1
    return np.ascontiguousarray(x), y


def _export(torch: Any, net: Any, out: Path) -> int:
    net.eval()
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
        torch.onnx.export(
            net,
            (torch.zeros(1, N_CHANNELS, *CROP_SHAPE),),
            buf,
            dynamo=False,
            input_names=["crops"],
            output_names=["logits"],
            dynamic_axes={"crops": {0: "n"}, "logits": {0: "n"}},
            opset_version=17,
        )
    data = buf.getvalue()
    write_atomic(out, data)
    return len(data)


def train_unit_classifier(
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    n_sites: int = 60,
    epochs: int = 30,
    max_steps: int | None = None,
    scanned: bool = True,
    validate_every: int = 6,
    params: BevParams | None = None,
    progress: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train the lift classifier on simulated units and write it to ``out`` (ONNX).

    Parameters
    ----------
    out : path
        The ONNX file to write (atomically).
    seed : int
        Every random draw (sites, maps, augmentation, weights, batches) comes from it.
    n_sites : int
        Simulated sites (every ``validate_every``-th held back to measure the accuracy).
    epochs : int
        Passes over the training crops.
    max_steps : int, optional
        Stop after this many optimiser steps (a smoke test).
    scanned : bool
        Map sites with the ray-cast SLAM and TLS scanners too (else surface samples only).

    Returns
    -------
    TrainResult
    """
    torch = _torch()
    t0 = time.perf_counter()
    say = progress or (lambda line: None)
    if n_sites < 1 or epochs < 1:
        raise InvalidInputError(f"n_sites and epochs must be >= 1; got {n_sites}, {epochs}")
    dest = Path(out)
    if dest.suffix.lower() != ".onnx":
        raise InvalidInputError(f"{dest}: the classifier is written as ONNX; name it *.onnx")
    if not dest.parent.is_dir():
        raise InvalidInputError(f"{dest.parent}: no such folder; create it first")
    gen = np.random.default_rng(seed)
    x, y, site = simulated_lift_crops(
        n_sites=n_sites, rng=int(gen.integers(2**63)), scanned=scanned, params=params, progress=say
    )
    if not len(x):
        raise InvalidInputError("the simulated sites gave no labelled lift; add sites")
    val = (site % validate_every == validate_every - 1) if n_sites >= validate_every else None
    tr = ~val if val is not None else np.ones(len(x), bool)
    xt, yt = x[tr], y[tr]
    counts = np.bincount(yt, minlength=len(LIFT_CLASSES))
    named = dict(zip(LIFT_CLASSES, (int(n) for n in counts), strict=True))
    say(f"{len(xt)} training lifts: " + ", ".join(f"{c} {n}" for c, n in named.items()))
    torch.manual_seed(int(gen.integers(2**31)))
    torch.set_num_threads(max(1, min(2, os.cpu_count() or 1)))
    net = _network(torch)
    weight = torch.tensor(
        1.0 / np.sqrt(np.maximum(counts, 1) / max(counts.sum(), 1)), dtype=torch.float32
    )
    loss_fn = torch.nn.CrossEntropyLoss(weight=weight / weight.mean(), ignore_index=-1)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3, weight_decay=1e-4)
    steps = 0
    batch = 64
    total = epochs * max(int(np.ceil(len(xt) / batch)), 1)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, total_steps=total)
    net.train()
    done = False
    for epoch in range(epochs):
        xa, ya = _augment(xt, yt, gen)
        order = gen.permutation(len(xa))
        run = 0.0
        for k in range(0, len(order), batch):
            idx = order[k : k + batch]
            xb = torch.from_numpy(xa[idx])
            yb = torch.from_numpy(ya[idx])
            if (yb >= 0).sum() == 0:
                continue
            opt.zero_grad()
            loss = loss_fn(net(xb), yb)
            loss.backward()
            opt.step()
            if steps < total - 1:
                sched.step()
            steps += 1
            run += float(loss.item())
            if max_steps is not None and steps >= max_steps:
                done = True
                break
        say(f"epoch {epoch + 1}/{epochs}: loss {run / max(1, int(np.ceil(len(xa) / batch))):.3f}")
        if done:
            break
    acc: float | None = None
    recall: dict[str, float | None] = {}
    net.eval()
    if val is not None and val.any():
        with torch.no_grad():
            pred = net(torch.from_numpy(x[val])).argmax(dim=1).numpy()
        acc = float((pred == y[val]).mean())
        for i, c in enumerate(LIFT_CLASSES):
            m = y[val] == i
            recall[c] = float((pred[m] == i).mean()) if m.any() else None
        say(
            f"held-back sites: accuracy {acc:.3f}, recall "
            + ", ".join(f"{c} {'-' if v is None else f'{v:.3f}'}" for c, v in recall.items())
        )
    size = _export(torch, net, dest)
    return TrainResult(
        out=str(dest),
        seed=seed,
        n_sites=n_sites,
        n_train=len(xt),
        n_validate=int(val.sum()) if val is not None else 0,
        steps=steps,
        class_counts=named,
        validate_accuracy=acc,
        validate_recall=recall,
        model_bytes=size,
        seconds=time.perf_counter() - t0,
    )
