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


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(module, imported names, line) of every cdpr import in a file, TYPE_CHECKING excluded."""
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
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


def test_no_import_circles():
    edges = {m: {t for t, _, _ in imps if t in MODULES and t != m} for m, imps in GRAPH.items()}
    # faces import their modules by design; a module importing its own face is caught above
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


# ----------------------------------------------------------------------------------- the faces
#: Most names a face may export (docs/architecture.md, "Faces"): what a user calls fits in a head.
MAX_FACE = 16
#: Faces allowed more names, with why: the composition root re-exports the model classes, the
#: model files and the 11 typed errors of cdpr.errors that users catch (``except cdpr.X``);
#: the workspace face, the map, the hulls and the seven criteria users pass to them.
FACE_SIZE_EXCEPTIONS = {"cdpr": 24, "cdpr.workspace": 18}
#: Exported names equal to a submodule's name, with why: the console script's entry point
#: ``cdpr.cli.main:main`` (pyproject.toml) is conventionally ``main``; renaming the module
#: cdpr/cli/main.py would lift it.
SHADOW_EXCEPTIONS = {("cdpr.cli", "main")}


def _face_all(pkg: str) -> tuple[list[str], set[str]]:
    """``__all__`` of a face as written (a literal list of strings) and every name it binds."""
    tree = ast.parse(MODULES[pkg].read_text())
    names: list[str] | None = None
    bound: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            bound.update(a.asname or a.name for a in node.names)
        elif isinstance(node, ast.Import):
            bound.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name) and t.id == "__all__":
                    assert isinstance(node.value, ast.List) and all(
                        isinstance(e, ast.Constant) and isinstance(e.value, str)
                        for e in node.value.elts), f"{pkg}: __all__ is not a literal list of strings"
                    names = [e.value for e in node.value.elts]
                elif isinstance(t, ast.Name):
                    bound.add(t.id)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            bound.add(node.name)
    assert names is not None, f"{pkg} has no __all__"
    return names, bound


def _submodules(pkg: str) -> set[str]:
    prefix = pkg + "."
    return {m[len(prefix):] for m in MODULES if m.startswith(prefix) and "." not in m[len(prefix):]}


@pytest.mark.parametrize("pkg", sorted(PACKAGES))
def test_face_all_is_bound_sized_and_shadows_no_submodule(pkg):
    names, bound = _face_all(pkg)
    assert len(names) == len(set(names)), f"{pkg}.__all__ repeats names"
    unbound = [n for n in names if n not in bound]
    assert not unbound, f"{pkg}.__all__ names what its __init__ neither defines nor imports: {unbound}"
    limit = FACE_SIZE_EXCEPTIONS.get(pkg, MAX_FACE)
    assert len(names) <= limit, (f"{pkg} exports {len(names)} names (> {limit}): export what a user "
                                 "calls, import internals from their defining modules")
    shadow = sorted(n for n in set(names) & _submodules(pkg) if (pkg, n) not in SHADOW_EXCEPTIONS)
    assert not shadow, f"{pkg} exports {shadow}, which hide(s) the submodule(s) of the same name"
    leaked = sorted(n for n in bound if not n.startswith("_") and n not in names
                    and n not in _submodules(pkg) and n != "cdpr")
    assert not leaked, f"{pkg} binds names outside __all__: {leaked}"


def test_exception_lists_are_still_needed():
    for pkg, limit in FACE_SIZE_EXCEPTIONS.items():
        assert MAX_FACE < len(_face_all(pkg)[0]) <= limit, f"shrink FACE_SIZE_EXCEPTIONS[{pkg!r}]"
    for pkg, name in SHADOW_EXCEPTIONS:
        assert name in _face_all(pkg)[0] and name in _submodules(pkg), f"drop {(pkg, name)}"


# --------------------------------------------------------------------------- one owner of caches
#: The one owner of built objects (issue 21 item 2).
CACHE_OWNER = "cdpr.cache"
#: Module-level mutable state that is not a cache of built objects: registries filled at import,
#: a warn-once set, tiny index tables keyed by a cable count.
NOT_CACHES = {
    "cdpr.actuator.registry:METHODS",  # the method registry (register / lookup)
    "cdpr.cli.common:COMMANDS",  # the subcommand registry
    "cdpr.codegen:_WARNED",  # warn once per cache folder
    # each thread's index of weak references to cache entries (its one-pose buffers): owns no
    # built object, an entry evicted or cleared dies with it (tests/tensions)
    "cdpr.tensions.evaluation:_INDEX",
}
#: Caches of built objects still outside cdpr.cache, to be moved there (issue 21 item 2); shrink
#: this list as they go. Owner in brackets.
CACHES_TO_MOVE: set[str] = set()
_CONTAINERS = {"dict", "OrderedDict", "defaultdict", "WeakValueDictionary", "WeakKeyDictionary",
               "set", "list", "local"}
_CACHE_DECORATORS = {"lru_cache", "cache"}


def _name_of(node: ast.AST) -> str | None:
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Name):
        return node.id
    return node.attr if isinstance(node, ast.Attribute) else None


def _module_caches(module: str) -> set[str]:
    """Module-level empty containers and lru_cache'd functions of a module (``module:name``)."""
    tree = ast.parse(MODULES[module].read_text())
    out = set()
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
            v = node.value
            empty = ((isinstance(v, ast.Dict) and not v.keys)
                     or (isinstance(v, (ast.List, ast.Set)) and not v.elts)
                     or (isinstance(v, ast.Call) and _name_of(v) in _CONTAINERS
                         and (not v.args or _name_of(v) == "defaultdict")))
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            out.update(f"{module}:{t.id}" for t in targets
                       if empty and isinstance(t, ast.Name) and t.id != "__all__")
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and any(
                _name_of(d) in _CACHE_DECORATORS for d in node.decorator_list):
            out.add(f"{module}:{node.name}")
    return out


def test_no_module_level_cache_outside_the_cache_owner():
    found = set().union(*(_module_caches(m) for m in MODULES if m != CACHE_OWNER))
    new = sorted(found - NOT_CACHES - CACHES_TO_MOVE)
    assert not new, (f"module-level caches/mutable state outside {CACHE_OWNER}: {new}; "
                     "keep built objects in cdpr.cache")
    gone = sorted((NOT_CACHES | CACHES_TO_MOVE) - found)
    assert not gone, f"allow-listed but gone (remove from the lists): {gone}"


# ------------------------------------------------------------------- circles, type hints included
#: Circles that close only through ``if TYPE_CHECKING:`` imports, still to be untied (none: the
#: identify circle problem <-> results <-> spring_fit is gone).
TYPE_ONLY_CIRCLES: set[frozenset[str]] = set()


def test_no_import_circle_inside_a_subpackage_even_through_type_hints():
    edges: dict[str, set[str]] = {}
    for m, f in MODULES.items():
        if m in PACKAGES:
            continue  # faces import their modules by design
        targets = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module in MODULES:
                subs = {f"{node.module}.{a.name}" for a in node.names} & set(MODULES)
                targets |= subs or {node.module}
            elif isinstance(node, ast.Import):
                targets |= {a.name for a in node.names if a.name in MODULES}
        edges[m] = {t for t in targets - PACKAGES - {m} if _unit(t) == _unit(m)}
    # Tarjan's strongly connected components: every circle lies inside one of size > 1
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    comps: list[frozenset[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = {stack.pop()}
            while v not in comp:
                comp.add(stack.pop())
            if len(comp) > 1:
                comps.append(frozenset(comp))

    for v in sorted(edges):
        if v not in index:
            strong(v)
    new = [sorted(c) for c in comps if c not in TYPE_ONLY_CIRCLES]
    assert not new, f"import circles (type-only imports included): {new}"
    gone = [sorted(c) for c in TYPE_ONLY_CIRCLES if c not in comps]
    assert not gone, f"untied: remove from TYPE_ONLY_CIRCLES: {gone}"


def test_the_faces_table_of_docs_matches_every_all():
    text = (ROOT / "docs" / "architecture.md").read_text()
    rows = re.findall(r"^\| `(cdpr[\w.]*)` \| (\d+) \| (.*) \|$", text, re.M)
    table = {face: (int(n), re.findall(r"`(\w+)`", names)) for face, n, names in rows}
    assert set(table) == PACKAGES, f"faces table rows differ: {sorted(set(table) ^ PACKAGES)}"
    for pkg in sorted(PACKAGES):
        names = _face_all(pkg)[0]
        assert table[pkg][0] == len(names) and set(table[pkg][1]) == set(names), (
            f"docs/architecture.md's faces table row of {pkg} differs from its __all__")
