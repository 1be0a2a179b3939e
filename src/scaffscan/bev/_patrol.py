"""Patrol helpers: waypoints recorded from a trajectory, the arrival test, a route replay.

As in the study: while the robot is driven round the scaffold its pose is kept every few
seconds (4 s) as a waypoint; on patrol it heads for each waypoint in turn and counts it reached
within a radius (0.6 m) in plan.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from scaffscan._validate import as_points
from scaffscan.errors import InvalidInputError
from scaffscan.typing import ArrayLike, FloatArray

__all__ = [
    "ARRIVAL_RADIUS",
    "WAYPOINT_EVERY",
    "arrived",
    "read_route",
    "read_trajectory",
    "record_waypoints",
    "replay_route",
]

WAYPOINT_EVERY = 4.0
"""Seconds between recorded waypoints (the study's)."""

ARRIVAL_RADIUS = 0.6
"""A waypoint is reached within this distance in plan, metres (the study's)."""


def read_trajectory(path: str | os.PathLike[str]) -> tuple[FloatArray, FloatArray]:
    """Times (n,) in seconds and positions (n, 3) in metres of a trajectory file.

    TUM format (``t x y z qx qy qz qw`` a line, ``#`` comments), or CSV with a header naming
    ``t`` (or ``time``, ``timestamp``), ``x``, ``y`` and ``z``. Times must increase.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except UnicodeDecodeError:
        raise InvalidInputError(f"{p}: not a text trajectory (TUM or CSV)") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InvalidInputError(f"{p}: no poses; expected TUM lines 't x y z qx qy qz qw' or CSV")
    if "," in lines[0]:
        rows = list(csv.reader(lines))
        head = [h.strip().lower() for h in rows[0]]
        tcol = next((head.index(n) for n in ("t", "time", "timestamp") if n in head), None)
        if tcol is None or not {"x", "y", "z"} <= set(head):
            raise InvalidInputError(
                f"{p}: the CSV header must name t (or time, timestamp), x, y and z; got {rows[0]}"
            )
        cols = [tcol, head.index("x"), head.index("y"), head.index("z")]
        body = rows[1:]
    else:
        cols = [0, 1, 2, 3]
        body = [ln.split() for ln in lines]
    try:
        arr = np.array([[float(r[c]) for c in cols] for r in body], dtype=np.float64)
    except (ValueError, IndexError):
        raise InvalidInputError(f"{p}: a pose line is not numbers t x y z ...") from None
    if len(arr) == 0 or not np.isfinite(arr).all():
        raise InvalidInputError(f"{p}: no finite poses")
    if (np.diff(arr[:, 0]) < 0).any():
        raise InvalidInputError(f"{p}: times must increase; sort the poses by time")
    return arr[:, 0], arr[:, 1:4]


def record_waypoints(
    times: ArrayLike, positions: ArrayLike, *, every: float = WAYPOINT_EVERY
) -> FloatArray:
    """Waypoints (k, 3) from a trajectory: the first pose, then the first pose ``every``
    seconds or more after the last kept one, and the last pose.

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> record_waypoints(t, np.column_stack([t, 0 * t, 0 * t]), every=4)[:, 0].tolist()
    [0.0, 4.0, 8.0, 9.0]
    """
    t = np.asarray(times, dtype=np.float64).ravel()
    xyz = as_points(positions, name="positions")
    if len(t) != len(xyz) or len(t) == 0:
        raise InvalidInputError(
            f"times and positions must be as many, at least one; got {len(t)} and {len(xyz)}"
        )
    if not every > 0:
        raise InvalidInputError(f"every must be > 0 seconds; got {every}")
    keep = [0]
    for i in range(1, len(t)):
        if t[i] - t[keep[-1]] >= every:
            keep.append(i)
    if keep[-1] != len(t) - 1:
        keep.append(len(t) - 1)
    return xyz[keep].copy()


def arrived(position: ArrayLike, goal: ArrayLike, *, radius: float = ARRIVAL_RADIUS) -> bool:
    """Whether ``position`` is within ``radius`` metres of ``goal`` in plan (x, y)."""
    a = np.asarray(position, dtype=np.float64).ravel()
    b = np.asarray(goal, dtype=np.float64).ravel()
    return bool(np.hypot(a[0] - b[0], a[1] - b[1]) <= radius)


def replay_route(
    waypoints: ArrayLike, positions: Iterable[ArrayLike], *, radius: float = ARRIVAL_RADIUS
) -> Iterator[tuple[int, FloatArray | None]]:
    """For each position the robot reports, the index and position of the goal it should head
    for next (``(len(waypoints), None)`` once the route is done): a goal is passed when the
    robot arrives within ``radius`` of it, and the next one becomes the goal.

    Examples
    --------
    >>> wps = [[0, 0, 0], [2, 0, 0]]
    >>> [i for i, _ in replay_route(wps, [[0.1, 0, 0], [1.0, 0, 0], [1.9, 0, 0]])]
    [1, 1, 2]
    """
    wps = as_points(waypoints, min_count=1, name="waypoints")
    i = 0
    for pos in positions:
        while i < len(wps) and arrived(pos, wps[i], radius=radius):
            i += 1
        yield (i, wps[i].copy()) if i < len(wps) else (i, None)


def read_route(path: str | os.PathLike[str]) -> FloatArray:
    """Waypoints (k, 3), metres, of a route CSV with an ``x,y,z`` header (``patrol record``)."""
    p = Path(path)
    rows = [ln for ln in p.read_text().splitlines() if ln.strip()]
    if not rows or [h.strip().lower() for h in rows[0].split(",")][:3] != ["x", "y", "z"]:
        raise InvalidInputError(f"{p}: a route is a CSV with the header x,y,z (patrol record)")
    try:
        wps = np.array([[float(v) for v in r.split(",")[:3]] for r in rows[1:]], dtype=np.float64)
    except ValueError:
        raise InvalidInputError(f"{p}: a waypoint line is not three numbers x,y,z") from None
    if len(wps) == 0 or wps.shape[1] != 3 or not np.isfinite(wps).all():
        raise InvalidInputError(f"{p}: the route holds no finite waypoint")
    return wps
