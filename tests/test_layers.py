"""Each layer imports only the layers before it (the architecture in the README), nothing inside
the package imports the package root, and no module imports itself back through others."""

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "scaffscan"

# rank of each top-level module or sub-package; a module may import ranks <= its own.
# Only layers that exist are listed: a new layer (segment, report, export, bev, ...) adds its
# line when its first module is written.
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
    "segment": 5,
    "evaluate": 7,
    "register": 6,
    "rules": 7,
    "compliance": 7,
    "changes": 7,
    "report": 8,
    "export": 8.5,
    "bev": 8,
    "pipeline": 9,
    "cli": 10,
    "__main__": 11,
}
# modules of the same rank that must not import each other (a new layer joins its group here)
SIBLINGS = [
    {"io", "synth", "drawing"},
    {"detect", "segment"},
    {"rules", "compliance", "evaluate", "changes"},
]


def _layer(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0].removesuffix(".py")


def _module(path: Path) -> str:
    """The dotted name of a source file: ``scaffscan.rules._base``, ``scaffscan.rules``."""
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _statements(path: Path) -> Iterator[tuple[str, tuple[str, ...], int]]:
    """Every import in a file, at module level, in a function or under ``TYPE_CHECKING``: the
    module it names (a relative one resolved), the names it takes from it (none for ``import``)
    and its line."""
    here = _module(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, (), node.lineno
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                module = ".".join([*base, module] if module else base)
            yield module, tuple(alias.name for alias in node.names), node.lineno


def _imports(path: Path) -> Iterator[str]:
    """The layers (top-level modules or sub-packages of scaffscan) a file imports."""
    for module, names, _ in _statements(path):
        parts = module.split(".")
        if parts[0] != "scaffscan":
            continue
        if len(parts) > 1:
            yield parts[1]
        else:  # from scaffscan import pipeline: the layer named (the root itself is refused below)
            yield from (name for name in names if name in RANK)


FILES = sorted(p for p in SRC.rglob("*.py") if p.name != "__init__.py" or p.parent != SRC)


def test_there_are_modules_to_check():
    """An empty FILES would make every parametrised test below a skip, not a failure."""
    assert len(FILES) > 100
    assert {_layer(p) for p in FILES} >= set(RANK) - {"__main__"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_module_imports_only_earlier_layers(path):
    own = _layer(path)
    assert own in RANK, f"{own} has no place in the layer table; add it"
    for target in _imports(path):
        if target == own:
            continue
        assert target in RANK, f"{own} imports {target}, which has no place in the layer table"
        assert RANK[target] <= RANK[own], f"{own} must not import {target}"
        for group in SIBLINGS:
            assert not (own in group and target in group), f"{own} must not import {target}"


@pytest.mark.parametrize(
    "path", [p for p in FILES if p.name != "__main__.py"], ids=lambda p: str(p.relative_to(SRC))
)
def test_no_module_imports_the_package_root(path):
    # `from scaffscan import x` runs the root's every import first: import the module itself
    # (`from scaffscan.rules import load_rules`, `import scaffscan.pipeline as pipeline`)
    for module, names, line in _statements(path):
        assert not (module == "scaffscan" and not names), f"line {line}: `import scaffscan`"
        assert module != "scaffscan", f"line {line}: `from scaffscan import {', '.join(names)}`"


MODULES = {_module(p): p for p in sorted(SRC.rglob("*.py"))}


def _graph() -> dict[str, list[str]]:
    """Module -> the modules of the package it imports by name, anywhere in its file."""
    graph: dict[str, list[str]] = {}
    for name, path in MODULES.items():
        targets = []
        for module, names, _ in _statements(path):
            subs = [f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES]
            targets += subs  # from scaffscan.rules import _checks: the module _checks
            if len(subs) < len(names) or not names:  # a name defined in the module; import x.y
                targets.append(module)
        graph[name] = [t for t in dict.fromkeys(targets) if t in MODULES and t != name]
    return graph


def _cycles(graph: dict[str, list[str]]) -> list[list[str]]:
    """One import cycle (as the path that closes it) per strongly connected group of modules."""
    found: list[list[str]] = []
    seen: set[frozenset[str]] = set()
    done: set[str] = set()

    def visit(node: str, path: list[str]) -> None:
        for nxt in graph[node]:
            if nxt in path:
                cycle = path[path.index(nxt) :] + [nxt]
                if frozenset(cycle) not in seen:
                    seen.add(frozenset(cycle))
                    found.append(cycle)
            elif nxt not in done:
                visit(nxt, [*path, nxt])
        done.add(node)

    for start in graph:
        if start not in done:
            visit(start, [start])
    return found


def test_relative_imports_are_resolved(tmp_path, monkeypatch):
    root = tmp_path / "scaffscan"
    (root / "detect").mkdir(parents=True)
    (root / "detect" / "__init__.py").write_text("from . import _a\nfrom .._units import U\n")
    (root / "detect" / "_a.py").write_text(
        "from ..synth import x\nfrom . import _b\n\n\ndef f():\n    from .. import pipeline\n"
    )
    monkeypatch.setitem(globals(), "SRC", root)
    assert list(_statements(root / "detect" / "__init__.py")) == [
        ("scaffscan.detect", ("_a",), 1),
        ("scaffscan._units", ("U",), 2),
    ]
    assert list(_statements(root / "detect" / "_a.py")) == [
        ("scaffscan.synth", ("x",), 1),
        ("scaffscan.detect", ("_b",), 2),
        ("scaffscan", ("pipeline",), 6),  # the package root: refused inside the package
    ]
    assert list(_imports(root / "detect" / "_a.py")) == ["synth", "detect", "pipeline"]


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": ["b"], "b": ["c"], "c": ["a", "d"], "d": []}
    assert _cycles(graph) == [["a", "b", "c", "a"]]
    assert _cycles({"a": ["b"], "b": [], "c": ["a"]}) == []


def test_the_module_graph_sees_relative_and_function_level_imports():
    graph = _graph()
    assert "scaffscan.rules._checks" in graph["scaffscan.rules"]
    assert "scaffscan.rules._platforms" in graph["scaffscan.rules._checks"]
    assert "scaffscan.pipeline" in graph["scaffscan.cli._commands"]


def test_no_import_cycle_between_modules():
    # a module that imports (at module level, in a function or for type checking only) a module
    # that imports it back: one of them belongs in a third module both import
    cycles = _cycles(_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_package_root_only_re_exports():
    tree = ast.parse((SRC / "__init__.py").read_text())
    kinds = {type(n).__name__ for n in tree.body}
    assert kinds <= {"Expr", "ImportFrom", "Import", "Assign"}


# pairs of layers that must not import each other even where the ranks allow it: compliance
# re-casts rays on the design with geometry's RayCaster and model's mesh_scaffold, never synth's
FORBIDDEN = {("compliance", "synth")}


@pytest.mark.parametrize("pair", sorted(FORBIDDEN), ids="->".join)
def test_forbidden_imports(pair):
    importer, imported = pair
    files = [p for p in FILES if _layer(p) == importer]
    assert files, f"no module of {importer} found"
    for path in files:
        assert imported not in set(_imports(path)), f"{path.relative_to(SRC)} imports {imported}"
