"""A real browser for the report tests: Debian's ``chromium`` driven by Playwright through
``executable_path`` (never ``playwright install``, which downloads a browser build).

Where chromium is missing and the tests run as root (CI does), it is installed with apt-get.
Without a browser the browser tests are skipped on a developer's machine, with the reason, and
fail in CI (``CI`` set, as ``.ci/run`` sets it): CI must not pass with them left out.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ARTEFACTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "artefacts"


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def _find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


def _apt_install() -> str:
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        return "not root or no apt-get"
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in (
        ["apt-get", "update", "-qq"],
        ["apt-get", "install", "-y", "-qq", "--no-install-recommends", "chromium"],
    ):
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900, check=False)
        if r.returncode != 0:
            return f"{' '.join(cmd)} failed: {r.stderr.strip()[-300:]}"
    return ""


def _unavailable(why: str) -> None:
    if in_ci():
        pytest.fail(f"{why}: CI must run the browser tests")
    pytest.skip(f"{why}; in CI this is a failure")


@pytest.fixture(scope="session")
def chromium() -> str:
    """The path of a chromium executable, installed with apt-get where missing and allowed."""
    path = _find_chromium()
    if path is None:
        problem = _apt_install()
        path = _find_chromium()
        if path is None:
            _unavailable(
                f"no chromium ({problem or 'apt-get install chromium did not provide it'})"
            )
    assert path is not None
    return path


@pytest.fixture(scope="session")
def browser(chromium):
    """A headless chromium under Playwright (software WebGL), for the session."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[dev]')")
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=chromium,
            args=[
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--ignore-gpu-blocklist",
            ],
        )
        yield b
        b.close()


@pytest.fixture(scope="session")
def artefacts() -> Path:
    """Where screenshots are kept (benchmarks/results/artefacts, ignored by git)."""
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    return ARTEFACTS
