"""Point-to-line / point-to-plane ICP of a design's member samples onto the as-built ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree as KDTree

from scaffscan.geometry import RigidTransform
from scaffscan.register._params import AlignParams
from scaffscan.register._samples import Samples
from scaffscan.typing import FloatArray, IntArray

__all__ = ["Target", "icp", "make_target"]


@dataclass(frozen=True, eq=False)
class Target:
    """The as-built samples, centred (kd-tree in centred coordinates), with their projectors:
    I - d d^T for a line sample, n n^T for a plane sample."""

    xyz: FloatArray
    proj: FloatArray
    centre: FloatArray
    tree: KDTree


def make_target(samples: Samples, centre: FloatArray) -> Target:
    """The as-built ``samples`` as an ICP target, centred on ``centre`` (3,)."""
    xyz = np.ascontiguousarray(samples.xyz - centre)
    dd, nn = samples.direction, samples.normal
    proj = np.eye(3)[None] - dd[:, :, None] * dd[:, None, :]
    plane = np.abs(nn).sum(axis=1) > 0
    proj[plane] = nn[plane, :, None] * nn[plane, None, :]
    return Target(xyz, proj, centre, KDTree(xyz))


def icp(
    T: RigidTransform, src: Samples, dst: Target, params: AlignParams
) -> tuple[RigidTransform, float, float]:
    """Point-to-line / point-to-plane ICP, yaw + translation (both models are levelled).

    Returns the transform, the agreement (fraction of source samples matched within the last
    gate) and the RMS residual of the matched samples, metres.
    """
    if len(src.xyz) == 0 or len(dst.xyz) == 0:
        return T, 0.0, float("inf")
    c = dst.centre
    # work in the target's centred frame: q = R (p - c) ... with p0 = source - nothing
    M = RigidTransform(translation=-c) @ T  # source -> centred target frame
    p0 = src.xyz
    n_src = len(p0)
    coarse = p0[:: params.coarse_every]
    for k, gate in enumerate(params.gates):
        pk = coarse if gate > params.fine_gate else p0
        p = pk @ M.rotation.T + M.translation
        dist, idx = dst.tree.query(np.ascontiguousarray(p), k=1, distance_upper_bound=gate)
        ok = dist < gate
        if ok.sum() < params.min_matches:
            return RigidTransform(translation=c) @ M, float(ok.sum() / n_src), float("inf")
        delta = _icp_step(p[ok], idx[ok], dst)
        M = RigidTransform.from_yaw_deg(np.degrees(delta[0]), translation=delta[1:4]) @ M
        if k >= params.converge_from and float(np.abs(delta).max()) < params.converged:
            break
    agreement, rms = _residual(p0 @ M.rotation.T + M.translation, dst, params.gates[-1])
    return RigidTransform(translation=c) @ M, agreement, rms


def _icp_step(pc: FloatArray, ii: IntArray, dst: Target) -> FloatArray:
    """The Gauss-Newton update (4,) (yaw in radians, then x, y, z in metres) that moves the
    matched source points ``pc`` (m, 3) towards their target samples ``ii`` (m,)."""
    P = dst.proj[ii]
    r = dst.xyz[ii] - pc
    # J = P [e_z x p, e_x, e_y, e_z]
    J = np.empty((len(pc), 3, 4))
    J[:, :, 0] = P[:, :, 0] * (-pc[:, 1:2]) + P[:, :, 1] * pc[:, 0:1]
    J[:, :, 1:] = P
    J2 = J.reshape(-1, 4)
    A = J2.T @ J2
    g = J2.T @ r.reshape(-1)  # P is a symmetric projector: J^T P r = J^T r
    A += np.eye(4) * (1e-9 * max(float(np.trace(A)), 1.0))
    return np.asarray(np.linalg.solve(A, g))


def _residual(p: FloatArray, dst: Target, gate: float) -> tuple[float, float]:
    """The fraction of the moved source points ``p`` (n, 3) with a target sample within
    ``gate`` metres, and the RMS of their projected residuals, metres (inf where none)."""
    dist, idx = dst.tree.query(np.ascontiguousarray(p), k=1, distance_upper_bound=gate)
    ok = dist < gate
    rms = float("inf")
    if ok.any():
        r = dst.xyz[idx[ok]] - p[ok]
        rp = np.einsum("nij,nj->ni", dst.proj[idx[ok]], r)
        rms = float(np.sqrt(np.mean((rp**2).sum(axis=1))))
    return float(ok.sum() / len(p)), rms
