"""The files an inspection leaves for people: report.html and the exports, picked by name.

``inspect --out DIR --formats html,ifc,...`` and ``export`` both come here. Each file is
written under a temporary name and renamed when complete; the folder is checked before any
work, so a bad one costs nothing and leaves nothing.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.export import (
    write_bcf,
    write_dxf,
    write_fcstd,
    write_glb,
    write_ifc,
    write_labelled,
)
from scaffscan.model import Report
from scaffscan.report import write_html
from scaffscan.typing import RngLike

__all__ = [
    "ALL_FORMATS",
    "FILE_NAMES",
    "NEEDS_CLOUD",
    "check_out_dir",
    "parse_formats",
    "write_output",
    "write_outputs",
]

FILE_NAMES: Mapping[str, str] = {
    "html": "report.html",
    "ifc": "report.ifc",
    "fcstd": "report.FCStd",
    "glb": "report.glb",
    "dxf": "report.dxf",
    "las": "labelled.laz",
    "bcf": "report.bcf",
}
"""The file each format is written to in the output folder."""

ALL_FORMATS: tuple[str, ...] = tuple(FILE_NAMES)
"""What ``--formats all`` writes."""

NEEDS_CLOUD = frozenset({"las"})
"""Formats that cannot be written without the scan (html and glb draw it where given)."""


def parse_formats(text: str | Sequence[str]) -> tuple[str, ...]:
    """``"html,ifc"`` -> ``("html", "ifc")``; ``"all"`` -> :data:`ALL_FORMATS`; unknown names are
    refused with the list of known ones."""
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [s.strip().lower() for s in items if s.strip()]
    if "all" in names:
        return ALL_FORMATS
    out: list[str] = []
    for n in names:
        n = {"laz": "las", "gltf": "glb", "freecad": "fcstd"}.get(n, n)
        if n not in FILE_NAMES:
            raise InvalidInputError(
                f"--formats: unknown format {n!r}; choose from {', '.join(ALL_FORMATS)} or all"
            )
        if n not in out:
            out.append(n)
    return tuple(out)


def check_out_dir(out_dir: str | os.PathLike[str]) -> Path:
    """Check that ``out_dir`` is, or can be made, a writable folder (nothing is created)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise InvalidInputError(f"{out}: {probe} is a file, not a folder; pick another --out")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{out}: {probe} is not writable; pick another --out")
    return out


def write_output(
    report: Report,
    fmt: str,
    path: str | os.PathLike[str],
    *,
    cloud: PointCloud | None = None,
    rng: RngLike = 0,
) -> Path:
    """Write one format of ``report`` to ``path`` (the cloud in the report's frame, metres)."""
    if fmt in NEEDS_CLOUD and cloud is None:
        raise InvalidInputError(f"{path}: a labelled cloud needs the scan; pass --cloud SCAN")
    if fmt == "html":
        return write_html(report, path, cloud=cloud, rng=rng)
    if fmt == "ifc":
        return write_ifc(report, path)
    if fmt == "fcstd":
        return write_fcstd(report, path)
    if fmt == "glb":
        return write_glb(report, path, cloud=cloud, rng=rng)
    if fmt == "dxf":
        return write_dxf(report, path)
    if fmt == "las":
        assert cloud is not None
        return write_labelled(report, cloud, path, rng=rng)
    if fmt == "bcf":
        return write_bcf(report, path)
    raise InvalidInputError(f"unknown format {fmt!r}; choose from {', '.join(ALL_FORMATS)}")


def write_outputs(
    report: Report,
    out_dir: str | os.PathLike[str],
    formats: Sequence[str],
    *,
    cloud: PointCloud | None = None,
    rng: RngLike = 0,
    on_written: Callable[[str, Path, float], None] | None = None,
) -> dict[str, Path]:
    """Write each of ``formats`` into ``out_dir`` as :data:`FILE_NAMES` names it; returns the
    paths. ``on_written(format, path, seconds)`` is called after each file."""
    out = check_out_dir(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for fmt in formats:
        t0 = time.perf_counter()
        written[fmt] = write_output(report, fmt, out / FILE_NAMES[fmt], cloud=cloud, rng=rng)
        if on_written is not None:
            on_written(fmt, written[fmt], time.perf_counter() - t0)
    return written
