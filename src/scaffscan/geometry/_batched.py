"""Batched small linear algebra over rows of arrays: row-wise dots, symmetric 3 x 3 solves,
concatenated index ranges. Knows nothing of scaffolds."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import FloatArray, IntArray

__all__ = ["concat_ranges", "row_dot", "solve_sym3"]


def solve_sym3(
    a00: FloatArray,
    a01: FloatArray,
    a02: FloatArray,
    a11: FloatArray,
    a12: FloatArray,
    a22: FloatArray,
    b0: FloatArray,
    b1: FloatArray,
    b2: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Solutions (m,) x 3 of symmetric 3 x 3 systems (m of them) by the adjugate.

    ``a00`` ... ``a22`` (m,) are the upper triangle of each matrix, ``b0`` ... ``b2`` (m,) the
    right-hand sides. A system whose determinant is exactly zero gets the zero solution.

    Examples
    --------
    >>> one, zero = np.ones(1), np.zeros(1)
    >>> [float(x[0]) for x in solve_sym3(2 * one, zero, zero, one, zero, one, one, one, one)]
    [0.5, 1.0, 1.0]
    """
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=det != 0)
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) * inv,
        (c01 * b0 + c11 * b1 + c12 * b2) * inv,
        (c02 * b0 + c12 * b1 + c22 * b2) * inv,
    )


def concat_ranges(start: IntArray, end: IntArray) -> IntArray:
    """The concatenated ranges ``start[i]:end[i]`` (k,).

    Examples
    --------
    >>> concat_ranges(np.array([0, 5]), np.array([2, 8])).tolist()
    [0, 1, 5, 6, 7]
    """
    n = end - start
    total = int(n.sum())
    out = np.repeat(start - (np.cumsum(n) - n), n) + np.arange(total, dtype=np.int64)
    return np.asarray(out, dtype=np.int64)


def row_dot(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise dot products (k,) of two (k, 3) arrays.

    Examples
    --------
    >>> row_dot(np.array([[1.0, 2.0, 3.0]]), np.array([[1.0, 1.0, 1.0]])).tolist()
    [6.0]
    """
    return np.asarray(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2])
