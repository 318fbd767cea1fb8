"""The package's layers (docs/architecture.md): no module imports a higher layer, no two
modules import each other, directly or round a longer circle."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "deckland"

LAYERS = (
    ("checks", "files", "cluster", "hardware"),
    ("sim", "models"),
    ("envs",),
    ("classic", "evaluation", "viz"),
    ("agents",),
    ("training",),
    ("bench",),
    ("studies",),
    ("cli",),
    ("__main__", "__init__"),
)
"""Lowest first. A module may import its own part and the parts of lower layers only;
``__init__`` is the package root (``import deckland``): no module imports it."""


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The deckland modules ``path`` imports anywhere in it (function bodies included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            raise AssertionError(f"{path}: a relative import; deckland imports absolutely")
        elif isinstance(node, ast.ImportFrom) and node.module:
            # ``from deckland.agents import zoo`` imports the module deckland.agents.zoo
            # (and the package's __init__); ``from deckland import checks`` imports a
            # bottom-layer module, not the package root's exports.
            submodules = [f"{node.module}.{alias.name}" for alias in node.names]
            root_modules = node.module == "deckland" and all(m in modules for m in submodules)
            names = submodules + ([] if root_modules else [node.module])
        else:
            continue
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name.startswith("deckland"):
                found.add(name)
    return found


def _part(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "__init__"
    return parts[1]


def _layer(module: str) -> int:
    part = _part(module)
    for level, parts in enumerate(LAYERS):
        if part in parts:
            return level
    raise AssertionError(f"{module}: its part {part!r} is in no layer; add it to LAYERS")


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(path, modules) - {name} for name, path in modules.items()}


def test_no_module_imports_a_higher_layer_or_a_sibling_part():
    wrong = []
    for module, imported in _graph().items():
        for other in imported:
            same_part = _part(other) == _part(module)
            if not same_part and _layer(other) >= _layer(module):
                wrong.append(f"{module} imports {other}")
    assert not wrong, "imports against the layers:\n" + "\n".join(sorted(wrong))


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in graph.get(node, ()):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_no_two_modules_import_each_other():
    # A package's __init__ re-exporting its own modules is not a circle of logic.
    graph = {
        module: {o for o in imported if not module.startswith(o + ".")}
        for module, imported in _graph().items()
    }
    assert not _cycles(graph)


@pytest.mark.parametrize(
    ("graph", "expected"),
    [
        ({"a": {"b"}, "b": {"a"}}, [["a", "b"]]),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, [["a", "b", "c"]]),
        ({"a": {"b"}, "b": set()}, []),
    ],
)
def test_the_cycle_finder_finds_circles(graph, expected):
    assert _cycles(graph) == expected


def test_every_import_is_seen(tmp_path):
    modules = {
        "deckland": None,
        "deckland.checks": None,
        "deckland.agents.zoo": None,
        "deckland.agents": None,
        "deckland.sim.world": None,
    }
    source = tmp_path / "m.py"
    source.write_text(
        "from deckland.agents import zoo\ndef f():\n    import deckland.sim.world\nimport numpy\n"
        "from deckland import checks\n"
    )
    assert _imports(source, modules) == {
        "deckland.agents",
        "deckland.agents.zoo",
        "deckland.sim.world",
        "deckland.checks",
    }
    source.write_text("from deckland import load_model\n")
    assert _imports(source, modules) == {"deckland"}


def test_a_relative_import_is_refused_not_skipped(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("from . import zoo\n")
    with pytest.raises(AssertionError, match="relative import"):
        _imports(source, {})
