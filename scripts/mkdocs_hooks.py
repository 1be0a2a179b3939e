"""MkDocs hook: add the pages made from the CLI parser, the rule packs and the benchmark results
(scripts/docs_pages.py) to the site at build time."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

_HERE = Path(__file__).resolve().parent


def _docs_pages() -> Any:
    spec = importlib.util.spec_from_file_location("docs_pages", _HERE / "docs_pages.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def on_files(files: Files, config: Any) -> Files:
    for path, text in _docs_pages().pages().items():
        files.append(File.generated(config, path, content=text))
    return files
