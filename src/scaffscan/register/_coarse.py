"""The coarse search of a pair of station scans, with no initial guess: each scan turned to the
scaffold's axes (its heading), then, for each of the four quarter turns, the plan correlation
of the scans' vertical structure (uprights, walls, stacks: the number of occupied height cells
above each plan cell) by FFT; the vertical offset of each peak from the correlation of height
histograms over the plan cells both scans see."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import fft

from scaffscan.geometry import RigidTransform
from scaffscan.register._station_params import StationParams
from scaffscan.register._station_prep import Station
from scaffscan.typing import FloatArray, IntArray

__all__ = ["PlanImages", "candidates", "plan_images"]


@dataclass(frozen=True, eq=False)
class PlanImages:
    """A station's plan images, one per quarter turn ``k`` (the scan turned by ``-heading +
    90 k`` degrees): the images' FFT on the survey's grid, their lowest cell, which pixels
    hold a point, and each point's pixel and height (metres) for the height histograms."""

    spectra: tuple[np.ndarray, ...]
    lowest: tuple[IntArray, ...]
    occupied: tuple[np.ndarray, ...]
    pixels: tuple[IntArray, ...]
    z: FloatArray
    turns: tuple[RigidTransform, ...]


def _turn(station: Station, k: int) -> RigidTransform:
    return RigidTransform.from_yaw_deg(-station.heading_deg + 90.0 * k)


def near_points(station: Station, params: StationParams) -> FloatArray:
    """The station's thinned points within ``coarse_radius`` of the scanner in plan."""
    xyz = station.xyz[station.distinct]
    return xyz[np.hypot(xyz[:, 0], xyz[:, 1]) < params.coarse_radius]


def grid_size(stations: list[Station], params: StationParams) -> int:
    """The side, in cells, of the survey's plan grid: twice the widest scan, so that the
    correlation of any two does not wrap."""
    span = 0
    for st in stations:
        p = near_points(st, params)
        if len(p):
            r = float(np.hypot(p[:, 0], p[:, 1]).max())
            span = max(span, int(np.ceil(2 * r * np.sqrt(2) / params.coarse_cell)) + 2)
    return int(fft.next_fast_len(2 * max(span, 4), real=True))


def plan_images(station: Station, size: int, params: StationParams) -> PlanImages:
    """The station's four plan images on a ``size`` x ``size`` grid, as spectra."""
    p0 = near_points(station, params)
    spectra, lowest, occupied, pixels, turns = [], [], [], [], []
    for k in range(4):
        T = _turn(station, k)
        p = p0 @ T.rotation.T
        keys = np.floor(p / params.coarse_cell).astype(np.int64)
        lo = keys.min(axis=0) if len(keys) else np.zeros(3, dtype=np.int64)
        keys -= lo
        span = keys.max(axis=0) + 1 if len(keys) else np.ones(3, dtype=np.int64)
        cells = np.unique((keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2])
        col = cells // span[2]
        ucol, count = np.unique(col, return_counts=True)
        img = np.zeros((size, size), dtype=np.float32)
        weight = np.clip(count - 1, 0, params.column_cap).astype(np.float32)
        img[ucol // span[1], ucol % span[1]] = weight
        spectra.append(fft.rfft2(img))
        lowest.append(lo[:2])
        occ = np.zeros((size, size), dtype=bool)
        occ[ucol // span[1], ucol % span[1]] = True
        occupied.append(occ)
        pixels.append(np.ascontiguousarray(keys[:, :2]))
        turns.append(T)
    return PlanImages(
        tuple(spectra), tuple(lowest), tuple(occupied), tuple(pixels), p0[:, 2].copy(), tuple(turns)
    )


def _peaks(corr: np.ndarray, n: int, sep: int) -> list[tuple[int, int, float]]:
    """The ``n`` highest cells of ``corr`` at least ``sep`` cells apart (wrapping)."""
    c = corr.copy()
    size = c.shape[0]
    out = []
    for _ in range(n):
        flat = int(np.argmax(c))
        i, j = divmod(flat, c.shape[1])
        v = float(c[i, j])
        if v <= 0:
            break
        out.append((i, j, v))
        ii = np.arange(i - sep, i + sep + 1) % size
        jj = np.arange(j - sep, j + sep + 1) % c.shape[1]
        c[np.ix_(ii, jj)] = 0.0
    return out


def _dz(a: PlanImages, b: PlanImages, k: int, shift: IntArray, params: StationParams) -> float:
    """The vertical offset b -> a of quarter turn ``k`` and plan shift ``shift`` (cells): the
    peak of the correlation in height, summed over the plan cells both see, of the cells'
    height occupancy (``z_bin``)."""
    size = a.occupied[0].shape[0]
    off = shift + b.lowest[k] - a.lowest[0]  # b's pixel + off = a's pixel
    pb = b.pixels[k] + off
    inb = ((pb >= 0) & (pb < size)).all(axis=1)
    inb[inb] = a.occupied[0][pb[inb, 0], pb[inb, 1]]
    pa = a.pixels[0]
    qa = pa - off
    ina = ((qa >= 0) & (qa < size)).all(axis=1)
    ina[ina] = b.occupied[k][qa[ina, 0], qa[ina, 1]]
    if not ina.any() or not inb.any():
        return 0.0
    ca = pa[ina, 0] * size + pa[ina, 1]
    cb = pb[inb, 0] * size + pb[inb, 1]
    za, zb = a.z[ina], b.z[inb]
    z0 = min(za.min(), zb.min())
    n_z = int((max(za.max(), zb.max()) - z0) / params.z_bin) + 1
    cols, inverse = np.unique(np.concatenate([ca, cb]), return_inverse=True)
    ra, rb = inverse[: len(ca)], inverse[len(ca) :]
    A = np.zeros((len(cols), n_z), dtype=np.float32)
    B = np.zeros((len(cols), n_z), dtype=np.float32)
    A[ra, ((za - z0) / params.z_bin).astype(np.int64)] = 1.0
    B[rb, ((zb - z0) / params.z_bin).astype(np.int64)] = 1.0
    m = fft.next_fast_len(2 * n_z, real=True)
    corr = fft.irfft(fft.rfft(A, n=m, axis=1) * np.conj(fft.rfft(B, n=m, axis=1)), n=m, axis=1)
    total = corr.sum(axis=0)
    lags = np.arange(m)
    lags[lags > m // 2] -= m
    dz = lags * params.z_bin
    total[np.abs(dz) > params.max_dz] = -1.0
    return float(dz[int(np.argmax(total))])


def candidates(
    a: PlanImages, b: PlanImages, size: int, params: StationParams
) -> list[tuple[float, RigidTransform]]:
    """Candidate transforms from station ``b``'s frame to station ``a``'s, with their
    correlation peaks, best first."""
    found: list[tuple[float, RigidTransform]] = []
    sep = max(1, round(params.peak_separation / params.coarse_cell))
    for k in range(4):
        corr = fft.irfft2(a.spectra[0] * np.conj(b.spectra[k]), s=(size, size))
        for i, j, v in _peaks(corr, params.peaks_per_heading, sep):
            s = np.array([i, j], dtype=np.int64)
            s[s > size // 2] -= size
            shift = s + a.lowest[0] - b.lowest[k]
            dz = _dz(a, b, k, shift, params)
            xy = shift * params.coarse_cell
            move = RigidTransform(translation=np.array([xy[0], xy[1], dz]))
            found.append((v, a.turns[0].inverse() @ move @ b.turns[k]))
    found.sort(key=lambda c: -c[0])
    if not found:
        return []
    floor = params.peak_floor * found[0][0]
    return [c for c in found if c[0] >= floor]
