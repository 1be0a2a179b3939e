"""A report scored against a truth (or design) report: recall over what the scan could show."""

from __future__ import annotations

import os
from pathlib import Path

from scaffscan.evaluate import Evaluation, evaluate, points_per_component
from scaffscan.io import read_cloud, read_report

__all__ = ["evaluate_report"]


def evaluate_report(
    report_path: str | os.PathLike[str],
    truth_path: str | os.PathLike[str],
    *,
    cloud_path: str | os.PathLike[str] | None = None,
) -> Evaluation:
    """Compare an as-built report with a truth (or design) report; returns an ``Evaluation``.

    Truth components with too few points in the scan are left out of recall when the scan is
    at hand (``cloud_path``, or the truth's own ``input.path`` if that file exists).
    """
    detected = read_report(report_path)
    truth = read_report(truth_path)
    if cloud_path is None and truth.input is not None:
        guess = Path(truth.input.path)
        if not guess.is_absolute():
            guess = Path(truth_path).parent / guess.name
        cloud_path = guess if guess.is_file() else None
    seen = None
    if cloud_path is not None:
        cloud = read_cloud(cloud_path)
        if "component" in cloud:
            seen = points_per_component(cloud, truth.model)
    return evaluate(detected.model, truth.model, truth_points=seen)
