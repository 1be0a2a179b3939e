"""Each layer imports only the layers before it (the architecture in the README)."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "scaffscan"

# rank of each top-level module or sub-package; a module may import ranks <= its own
RANK = {
    "errors": 0,
    "typing": 0,
    "_validate": 0,
    "_version": 0,
    "_units": 0,
    "geometry": 1,
    "cloud": 2,
    "model": 3,
    "_sheet_colours": 3.5,
    "io": 4,
    "synth": 4,
    "drawing": 4,
    "detect": 5,
    "evaluate": 7,
    "segment": 5,
    "register": 6,
    "rules": 7,
    "compliance": 7,
    "report": 8,
    "export": 8,
    "bev": 8,
    "pipeline": 9,
    "cli": 10,
    "__main__": 11,
}
# modules of the same rank that must not import each other
SIBLINGS = [
    {"io", "synth", "drawing"},
    {"detect", "segment"},
    {"rules", "compliance", "evaluate"},
]


def _layer(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "scaffscan" and len(parts) > 1:
                yield parts[1]


FILES = sorted(p for p in SRC.rglob("*.py") if p.name != "__init__.py" or p.parent != SRC)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_module_imports_only_earlier_layers(path):
    own = _layer(path)
    assert own in RANK, f"{own} has no place in the layer table; add it"
    for target in _imports(path):
        if target == own:
            continue
        assert RANK[target] <= RANK[own], f"{own} must not import {target}"
        for group in SIBLINGS:
            assert not (own in group and target in group), f"{own} must not import {target}"


def test_the_package_root_only_re_exports():
    tree = ast.parse((SRC / "__init__.py").read_text())
    kinds = {type(n).__name__ for n in tree.body}
    assert kinds <= {"Expr", "ImportFrom", "Import", "Assign"}
