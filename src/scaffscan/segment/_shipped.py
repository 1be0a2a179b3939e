"""Saving and loading trained segmenters, and the one shipped with the package.

A segmenter file is one line of JSON (format, scikit-learn version, parameters, how it was
trained, the SHA-256 of the payload) followed by an LZMA-compressed pickle of the segmenter.

Trust: unpickling can run code. Load only the shipped file (``segment/data/``) or files you
trained yourself with ``scaffscan train-segmenter``; the SHA-256 catches a damaged file, not a
forged one.
"""

from __future__ import annotations

import hashlib
import json
import lzma
import os
import pickle
import warnings
from importlib import resources
from pathlib import Path
from typing import Any

from scaffscan.errors import InvalidInputError, MissingDependencyError, NotFittedError
from scaffscan.segment._classical import ClassicalSegmenter

__all__ = ["FORMAT", "MODELS", "load_segmenter", "save_segmenter", "segmenter_info"]

FORMAT = "scaffscan.segmenter/1"
"""The first line's ``format``."""

MODELS = {"classical": "classical.segmenter"}
"""Shipped segmenters by name: the file in ``scaffscan/segment/data/``."""


def _sklearn_version() -> str:
    import sklearn

    return str(sklearn.__version__)


def save_segmenter(
    segmenter: ClassicalSegmenter, path: str | os.PathLike[str], *, training: Any = None
) -> Path:
    """Write a fitted segmenter to ``path`` (the file appears only when complete).

    ``training`` (JSON-able) records how it was trained, for whoever reads the file's first
    line. The same segmenter gives the same bytes.
    """
    if not hasattr(segmenter, "classifier_"):
        raise NotFittedError("only a fitted segmenter can be saved; call fit(clouds) first")
    target = Path(path)
    payload = lzma.compress(pickle.dumps(segmenter, protocol=5), preset=9)
    head = {
        "format": FORMAT,
        "model": "classical",
        "sklearn": _sklearn_version(),
        "params": segmenter.params.to_dict(),
        "training": training,
        "sha256": hashlib.sha256(payload).hexdigest(),
    }
    tmp = target.with_name(f".{target.name}.partial")
    try:
        with open(tmp, "wb") as fh:
            fh.write(json.dumps(head, sort_keys=True).encode() + b"\n")
            fh.write(payload)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InvalidInputError(f"{target}: cannot write ({exc.strerror or exc})") from exc
    return target


def _read(path: Path) -> tuple[dict[str, Any], bytes]:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InvalidInputError(
            f"{path}: cannot read the segmenter ({exc.strerror or exc}); give a file written by "
            "scaffscan train-segmenter"
        ) from exc
    line, _, payload = data.partition(b"\n")
    try:
        head = json.loads(line)
    except ValueError:
        head = None
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise InvalidInputError(
            f"{path}: not a scaffscan segmenter (no {FORMAT} header); give a file written by "
            "scaffscan train-segmenter"
        )
    if hashlib.sha256(payload).hexdigest() != head.get("sha256"):
        raise InvalidInputError(
            f"{path}: the segmenter's data does not match its checksum; the file is damaged, "
            "write it again with scaffscan train-segmenter"
        )
    return head, payload


def _path_of(path: str | os.PathLike[str] | None, model: str) -> Path:
    if path is not None:
        return Path(path)
    if model not in MODELS:
        raise InvalidInputError(
            f"no shipped segmenter {model!r}; the shipped ones are {', '.join(MODELS)}"
        )
    return Path(str(resources.files("scaffscan.segment") / "data" / MODELS[model]))


def segmenter_info(path: str | os.PathLike[str] | None = None, *, model: str = "classical") -> Any:
    """The first line of a segmenter file (the shipped ``model`` by default), as a dict."""
    head, _ = _read(_path_of(path, model))
    return head


def load_segmenter(
    path: str | os.PathLike[str] | None = None, *, model: str = "classical"
) -> ClassicalSegmenter:
    """A fitted segmenter: the shipped ``model``, or the file at ``path``.

    Raises
    ------
    InvalidInputError
        The file cannot be read, is not a segmenter, or is damaged.
    MissingDependencyError
        The file was written with another scikit-learn version than the one installed (its
        trees may not load faithfully): install that version, or train one with
        ``scaffscan train-segmenter`` and pass it.

    Examples
    --------
    >>> seg = load_segmenter()
    >>> type(seg).__name__, hasattr(seg, "classifier_")
    ('ClassicalSegmenter', True)
    """
    where = _path_of(path, model)
    head, payload = _read(where)
    have = _sklearn_version()
    if head.get("sklearn") != have:
        raise MissingDependencyError(
            f"{where}: written with scikit-learn {head.get('sklearn')}, but {have} is installed; "
            f"install scikit-learn=={head.get('sklearn')}, or run scaffscan train-segmenter "
            "--out PATH and pass that file"
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # version checked above
        seg = pickle.loads(lzma.decompress(payload))
    if not isinstance(seg, ClassicalSegmenter):
        raise InvalidInputError(f"{where}: holds a {type(seg).__name__}, not a segmenter")
    return seg
