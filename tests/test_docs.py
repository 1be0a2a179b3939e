"""The documentation: it builds without a warning or a broken link, every code block in it runs,
the command pages are the CLI's own help, and it speaks of the software, not of how it was made.

Code blocks: ``python`` blocks run in order in one namespace per page, ``bash`` blocks run their
``scaffscan`` lines through the CLI in process (exit code 0), both in an empty folder per page; a
page may open with a hidden ``<!-- setup ... -->`` comment holding Python that makes the files its
examples read (the README's is ``_README_SETUP`` here). ``toml`` blocks that declare a ``[pack]``
load as rule packs. ``text`` and ``jsonc`` blocks show output and are not run. The README's two
set-up commands are the ones CI runs (checked against ``.ci/run``), not run here.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest

from scaffscan.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md"))
USER_FACING = [ROOT / "README.md", *PAGES, *sorted((ROOT / "benchmarks" / "results").glob("*.md"))]

_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
_SETUP = re.compile(r"<!--\s*setup\s*\n(.*?)-->", re.S)
_PROCESS = re.compile(
    r"\bissues? #?\d+|\b(?:this|last|next|earlier|previous|at the) stop\b|\bstop \d+\b"
    r"|\bsessions?\b|\bhelpers?\b",
    re.I,
)
"""Words about how the work was done: they do not belong in the product."""
_SETUP_COMMANDS = 2
"""The README's set-up commands (demo, tests): run by CI, not here."""
_README_SETUP = """
import cv2
import scaffscan
from scaffscan import pipeline
from scaffscan.synth import render_sheet, write_design_dxf

scan = scaffscan.simulate(n_bays=2, n_lifts=1, resolution_deg=0.3, clutter=False, rng=2)
pipeline.write_synthetic(scan, "site.las")
pipeline.write_synthetic(scan, "site.e57")
scaffscan.write_cloud(scan.cloud.with_xyz(scan.cloud.xyz * 1000.0), "site-mm.las")
cv2.imwrite("sheet.png", render_sheet(scan.design).image)
write_design_dxf(scan.design, "design.dxf")
"""
"""The files the README's examples read (kept here: the README stays short)."""


def _docs_pages() -> Any:
    spec = importlib.util.spec_from_file_location("docs_pages", ROOT / "scripts" / "docs_pages.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _blocks(text: str) -> list[tuple[str, str]]:
    return [(m.group(1).lower(), m.group(2)) for m in _FENCE.finditer(text)]


def _id(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.mark.parametrize("path", USER_FACING, ids=_id)
def test_user_facing_text_speaks_of_the_software(path):
    hits = [m.group(0) for m in _PROCESS.finditer(path.read_text(encoding="utf-8"))]
    assert not hits, f"{_id(path)}: {hits}"


def test_generated_pages_speak_of_the_software():
    pages = _docs_pages().pages()
    assert "commands.md" in pages
    for name, text in pages.items():
        hits = [m.group(0) for m in _PROCESS.finditer(text)]
        assert not hits, f"{name}: {hits}"


def test_the_command_page_is_the_clis_own_help():
    module = _docs_pages()
    page = module.command_page()
    from scaffscan.cli._parser import _parser

    subs = module._subcommands(_parser())
    assert {"inspect", "design", "synth", "rules", "evaluate", "info", "demo"} <= set(subs)
    for name, sub in subs.items():
        assert f"## scaffscan {name}\n" in page
        assert module._help(sub).rstrip() in page


def test_every_pack_has_its_page_with_every_rule():
    from scaffscan.rules import PACKS, load_rules

    pages = _docs_pages().pages()
    assert PACKS
    for pid in PACKS:
        page = pages[f"packs/{pid}.md"]
        pack = load_rules(pid)
        assert pack.limits
        for rule in pack.limits:
            assert f"| `{rule}` |" in page


def test_readme_set_up_commands_are_the_ones_ci_runs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    bash = [body for lang, body in _blocks(readme) if lang == "bash"]
    setup = [ln for body in bash[:_SETUP_COMMANDS] for ln in body.splitlines() if ln.strip()]
    assert setup[1].startswith("python3 -m venv")
    assert "scaffscan demo" in setup[1]
    test_command = setup[3]
    assert test_command in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 150


def _run_bash(body: str, where: str) -> None:
    for line in body.splitlines():
        argv = shlex.split(line, comments=True)
        if not argv:
            continue
        assert argv[0] == "scaffscan", f"{where}: only scaffscan commands run here: {line!r}"
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(argv[1:])
        assert code == 0, f"{where}: {line!r} exited {code}\n{out.getvalue()[-2000:]}"


def _run_page(path: Path, tmp_path: Path) -> int:
    text = path.read_text(encoding="utf-8")
    if path.name == "README.md":  # the set-up commands are CI's
        fences = [m for m in _FENCE.finditer(text) if m.group(1) == "bash"]
        text = text[fences[_SETUP_COMMANDS - 1].end() :]
    namespace: dict[str, Any] = {"__name__": "__docs__"}
    ran = 0
    old = Path.cwd()
    os.chdir(tmp_path)
    try:
        setup = _SETUP.search(text)
        code = _README_SETUP if path.name == "README.md" else setup.group(1) if setup else ""
        exec(compile(code, f"{_id(path)}:setup", "exec"), namespace)
        for lang, body in _blocks(text):
            where = _id(path)
            if lang == "python":
                with contextlib.redirect_stdout(io.StringIO()):
                    exec(compile(body, where, "exec"), namespace)
                ran += 1
            elif lang == "bash":
                _run_bash(body, where)
                ran += 1
            elif lang == "toml" and "[pack]" in body:
                from scaffscan.rules import parse_rules

                assert parse_rules(tomllib.loads(body), origin=where).limits
                ran += 1
    finally:
        os.chdir(old)
    return ran


_RUNNABLE = [
    p
    for p in [ROOT / "README.md", *PAGES]
    if re.search(r"^```(python|bash)", p.read_text(encoding="utf-8"), re.M)
]


@pytest.mark.slow
@pytest.mark.parametrize("path", _RUNNABLE, ids=_id)
def test_every_code_block_runs(path, tmp_path, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert _run_page(path, tmp_path) > 0


def test_the_docs_build_with_no_warning_and_no_broken_link(tmp_path):
    if importlib.util.find_spec("mkdocs") is None:
        if os.environ.get("CI"):
            pytest.fail("mkdocs is not installed: the dev extra installs the docs extra")
        pytest.skip("mkdocs not installed (pip install -e '.[docs]')")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / "site" / "api" / "index.html").stat().st_size > 10_000
