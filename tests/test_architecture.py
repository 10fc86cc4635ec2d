"""The package's shape: the import graph of cdpr against the layer table of docs/architecture.md.

Built with ``ast`` from the source (imports inside functions included, ``if TYPE_CHECKING:``
blocks excluded), independently of importing anything.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "cdpr"
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PKG.rglob("*.py")):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()
PACKAGES = {m for m, f in MODULES.items() if f.name == "__init__.py"}


def _layers() -> dict[str, int]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    rows = re.findall(r"^\| (\d+) \| `(cdpr[\w.]*)` \|", text, re.M)
    assert rows, "docs/architecture.md has no layer table"
    return {unit: int(layer) for layer, unit in rows}


LAYERS = _layers()


def _unit(module: str) -> str:
    """The row of the layer table a module belongs to (its subpackage or core module)."""
    parts = module.split(".")
    return ".".join(parts[:2])


def _is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def _imports(path: Path, typing: bool = False) -> list[tuple[str, list[str], int]]:
    """(module, imported names, line) of every cdpr import in a file.

    ``if TYPE_CHECKING:`` blocks are excluded unless ``typing``.
    """
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node) and not typing:
            skip.update(id(n) for n in ast.walk(node))
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "cdpr":
            if node.level:
                raise AssertionError(f"{path}:{node.lineno}: relative import")
            names = [a.name for a in node.names]
            subs = [f"{node.module}.{n}" for n in names if f"{node.module}.{n}" in MODULES]
            if subs:  # "from cdpr.actuator import single": the submodule itself
                out += [(s, [], node.lineno) for s in subs]
            else:
                out.append((node.module, names, node.lineno))
        elif isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names if a.name.split(".")[0] == "cdpr"]
    return out


GRAPH = {m: _imports(f) for m, f in MODULES.items()}


def test_every_unit_is_in_the_layer_table():
    units = {_unit(m) for m in MODULES if m != "cdpr" and m != "cdpr.__main__"}
    assert units <= set(LAYERS), f"missing from docs/architecture.md: {sorted(units - set(LAYERS))}"


def test_imports_point_down_the_layers():
    bad = []
    for mod, imports in GRAPH.items():
        if mod in ("cdpr", "cdpr.__main__"):
            continue  # the composition root and the script entry sit on top
        for target, _, line in imports:
            src, dst = _unit(mod), _unit(target)
            if dst == "cdpr":
                bad.append(f"{mod}:{line} imports the top-level face")
            elif src != dst and LAYERS[dst] >= LAYERS[src]:
                bad.append(f"{mod}:{line} ({src}, layer {LAYERS[src]}) imports {target} "
                           f"({dst}, layer {LAYERS[dst]})")
    assert not bad, "\n".join(bad)


def test_no_import_through_a_face_from_inside():
    bad = [f"{mod}:{line} imports the face {target}"
           for mod, imports in GRAPH.items() if mod not in PACKAGES and mod != "cdpr.__main__"
           for target, _, line in imports if target in PACKAGES]
    bad += [f"{mod}:{line} (a face) imports another face {target}"
            for mod, imports in GRAPH.items() if mod in PACKAGES and mod != "cdpr"
            for target, _, line in imports if target in PACKAGES]
    assert not bad, "\n".join(bad)


def test_no_private_name_crosses_modules():
    bad = [f"{mod}:{line} imports {n} from {target}"
           for mod, imports in GRAPH.items() for target, names, line in imports
           for n in names if n.startswith("_") and target != mod]
    assert not bad, "\n".join(bad)


def _circle(edges: dict[str, set[str]]) -> None:
    """Fail with the first circle of the directed graph ``edges``, if any."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                raise AssertionError("import circle: " + " -> ".join([*stack[stack.index(t):], t]))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)


def test_no_import_circle_inside_a_subpackage_even_for_type_hints():
    # modules of one subpackage form a layered stack of concepts: not even a type hint (an
    # ``if TYPE_CHECKING:`` import) points back up; faces are left out (they import everything)
    inside = {m for m in MODULES if m not in PACKAGES and m.count(".") >= 2}
    edges = {m: {t for t, _, _ in _imports(MODULES[m], typing=True)
                 if t in inside and t != m and _package(t) == _package(m)} for m in inside}
    _circle(edges)


def _package(module: str) -> str:
    return module.rsplit(".", 1)[0]


def test_no_import_circles():
    edges = {m: {t for t, _, _ in imps if t in MODULES and t != m} for m, imps in GRAPH.items()}
    # faces import their modules by design; a module importing its own face is caught above
    _circle(edges)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module):
    n = len(MODULES[module].read_text().splitlines())
    assert n <= MAX_LINES, f"{module} has {n} lines (> {MAX_LINES}): split it by concept"


def test_faces_have_explicit_all_and_no_leaked_names():
    import importlib

    for pkg in sorted(PACKAGES):
        face = importlib.import_module(pkg)
        assert hasattr(face, "__all__"), pkg
        assert "annotations" not in face.__all__ and not hasattr(face, "annotations"), pkg
        missing = [n for n in face.__all__ if not hasattr(face, n)]
        assert not missing, f"{pkg}.__all__ names what it lacks: {missing}"
