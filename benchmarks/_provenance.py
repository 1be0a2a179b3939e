"""What a benchmark result was measured with: the commit, uncommitted src files, a digest."""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

SRC = Path(__file__).resolve().parents[1] / "src" / "scaffscan"


def digest(root: Path = SRC) -> str:
    """A short digest of a source tree's .py, .toml and .json files (names and contents)."""
    h = hashlib.sha256()
    files = [*root.rglob("*.py"), *root.rglob("*.toml"), *root.rglob("*.json")]
    for f in sorted(files):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args],
            cwd=SRC.parents[1],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.rstrip()


def src_state(root: Path = SRC) -> dict[str, Any]:
    """The commit, the uncommitted src files and the digest of ``root`` (others edit it)."""
    dirty = _git("status", "--porcelain", "--", "src")
    return {
        "commit": _git("rev-parse", "HEAD"),
        "uncommitted": [] if not dirty else [ln[3:] for ln in dirty.splitlines()],
        "digest": digest(root),
    }


def json_default(o: Any) -> Any:
    """``json.dumps(default=...)`` for numpy scalars and arrays."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON: {type(o).__name__}")
