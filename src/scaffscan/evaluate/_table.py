"""Rich tables of an :class:`~scaffscan.evaluate.Evaluation` for the terminal."""

from __future__ import annotations

import math

from rich.table import Table

from scaffscan.evaluate._metrics import SCORE_KEYS, ErrorStat, Evaluation

__all__ = ["render_error_table", "render_table"]

_LABEL = {"horizontal": "horizontal (L+T+G)", "tube": "all tubes", "toe_board": "toe-board"}
# quantity -> (column label, scale, unit)
_UNITS = {
    "position": ("axis position", 1000.0, "mm"),
    "angle_deg": ("angle", 1.0, "deg"),
    "length": ("length", 1000.0, "mm"),
    "diameter": ("diameter", 1000.0, "mm"),
    "centre": ("centre", 1000.0, "mm"),
    "width": ("width", 1000.0, "mm"),
    "height": ("height", 1000.0, "mm"),
    "top": ("top edge z", 1000.0, "mm"),
    "tilt_deg": ("tilt", 1.0, "deg"),
    "steps": ("steps", 1.0, "steps"),
}


def _fmt(v: float, digits: int = 3) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}f}"


def render_table(evaluation: Evaluation, *, title: str | None = "Detection") -> Table:
    """Detection counts and scores: one row per kind and group that has truth or detections.

    Columns: kind, truth, detected, TP, FP, FN, precision, recall, F1. A footer line gives the
    role accuracy, the stairs found and how many truth components were unobservable.

    Examples
    --------
    >>> from scaffscan.model import Component, ScaffoldModel, Tube
    >>> from scaffscan.evaluate import evaluate
    >>> truth = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    >>> render_table(evaluate(truth, truth)).row_count
    2
    """
    ev = evaluation
    table = Table(title=title, caption=_caption(ev))
    for name in ("kind", "truth", "detected", "TP", "FP", "FN", "precision", "recall", "F1"):
        table.add_column(name, justify="left" if name == "kind" else "right")
    for key in SCORE_KEYS:
        s = ev.scores[key]
        if s.truth == 0 and s.detected == 0:
            continue
        table.add_row(
            _LABEL.get(key, key),
            str(s.truth),
            str(s.detected),
            str(s.tp),
            str(s.fp),
            str(s.fn),
            _fmt(s.precision),
            _fmt(s.recall),
            _fmt(s.f1),
            end_section=key == "base_plate",
        )
    return table


def _caption(ev: Evaluation) -> str:
    parts = [f"role accuracy {_fmt(ev.role_accuracy)} ({ev.role_correct}/{ev.role_pairs} tubes)"]
    st = ev.stairs
    if st.truth or st.found:
        parts.append(
            f"stairs found {st.found}/{st.truth}, step count exact {st.steps_exact}/{st.found}"
        )
    if ev.min_points is not None:
        parts.append(
            f"{len(ev.unobservable)} truth components unobservable (< {ev.min_points} points), "
            f"{len(ev.ignored_detected)} detections of them ignored"
        )
    return "; ".join(parts)


def render_error_table(evaluation: Evaluation, *, title: str | None = "Geometric errors") -> Table:
    """Geometric errors of the matched pairs: one row per kind and quantity.

    Columns: kind, quantity, unit, pairs, mean |error|, max |error|, bias (mean signed error,
    detected minus truth). Lengths in millimetres, angles in degrees.
    """
    table = Table(title=title)
    for name in ("kind", "quantity", "unit", "pairs", "mean", "max", "bias"):
        table.add_column(name, justify="left" if name in ("kind", "quantity", "unit") else "right")
    for key, quantities in evaluation.errors.items():
        rows = [(q, e) for q, e in quantities.items() if e.n > 0]
        for i, (q, e) in enumerate(rows):
            label, scale, unit = _UNITS[q]
            table.add_row(
                _LABEL.get(key, key) if i == 0 else "",
                label,
                unit,
                str(e.n),
                *_scaled(e, scale),
                end_section=i == len(rows) - 1,
            )
    return table


def _scaled(e: ErrorStat, scale: float) -> tuple[str, str, str]:
    digits = 1 if scale > 1 else 2
    return (
        _fmt(e.mean * scale, digits),
        _fmt(e.max * scale, digits),
        _fmt(e.bias * scale, digits),
    )
