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


def machine() -> str:
    """This machine in a few words: cores, memory, Python, platform."""
    import os
    import platform

    try:
        pages = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        mem = f", {pages / 2**30:.0f} GiB"
    except (ValueError, OSError, AttributeError):
        mem = ""
    return f"{os.cpu_count()} cores{mem}, Python {platform.python_version()}, {platform.system()}"


def report_header(title: str, about: str, *, command: str) -> str:
    """The opening of a benchmark's Markdown report: what it measures, and the command, machine,
    date and commit it was measured with (a report without them cannot be rerun or trusted)."""
    import datetime

    state = src_state()
    commit = (state["commit"] or "unknown")[:12]
    if state["uncommitted"]:
        commit += f" with uncommitted changes to {', '.join(state['uncommitted'])}"
    return (
        f"# {title}\n\n{about}\n\n"
        f"- command: `{command}`\n"
        f"- machine: {machine()}\n"
        f"- date: {datetime.date.today().isoformat()}\n"
        f"- commit: {commit} (source digest {state['digest']})\n\n"
    )


def command_line(script: str, argv: list[str]) -> str:
    """How this run was started, as a user would type it."""
    return " ".join(["python", f"benchmarks/{script}", *argv])
