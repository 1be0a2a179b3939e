"""The house's size limits: no source module over 800 lines, no function body over 120.

A function's docstring (numpy style: parameters, returns, examples) does not count towards its
body; a long docstring is documentation, a long body is several ideas in one place.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "scaffscan"
FILES = sorted(SRC.rglob("*.py"))
MAX_MODULE_LINES = 800
MAX_BODY_LINES = 120


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the ``def`` to the function's end, less its docstring."""
    total = (node.end_lineno or node.lineno) - node.lineno + 1
    first = node.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        total -= (first.end_lineno or first.lineno) - first.lineno + 1
    return total


def test_there_are_modules_to_check():
    assert len(FILES) > 100


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_module_size(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_MODULE_LINES, f"{path.name}: {n} lines; split it by idea"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_function_size(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    long = [
        f"{node.name} ({_body_lines(node)} lines)"
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and _body_lines(node) > MAX_BODY_LINES
    ]
    assert not long, f"{path.name}: " + ", ".join(long)


def test_the_measure_counts_a_body():
    """A function of 130 statement lines is caught, its docstring of 200 lines is not counted."""
    doc = '"""' + "\n" * 200 + '"""'
    src = "def f():\n    " + doc + "\n" + "".join(f"    x{i} = {i}\n" for i in range(130))
    node = ast.parse(src).body[0]
    assert isinstance(node, ast.FunctionDef)
    assert _body_lines(node) == 131
