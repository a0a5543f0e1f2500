"""The shape of the house, read from the source with ast (nothing is imported):

- imports go one way: no cycle among alefsi/ and theory/ modules, counting lazy imports inside
  functions and the package __init__ files an import runs (`from alefsi.figures.style import x`
  runs alefsi/figures/__init__.py: an edge to alefsi.figures as well);
- the rooms keep their layer order (LAYERS: what each room may import);
- at most 8 modules directly in alefsi/, at most 40 in-function imports of the package's own
  modules (the rest at the top, where a reader sees them), sub-package __init__ files import
  nothing of the package but its errors;
- theory/ never imports alefsi or dolfin; no function over 100 lines.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("alefsi", "theory")

# room -> the rooms it may import (every room may import alefsi.errors and theory)
LAYERS = {
    "config": set(),
    "fem": {"config"},
    "output": {"config"},
    "data": {"config", "output"},
    "figures": {"config", "output", "data"},
    "timedomain": {"config", "fem", "output", "data"},
    "perturbation": {"config", "fem", "output", "data"},
    "harmonic": {"config", "fem", "output", "data"},
    "pipeline": {"config", "fem", "output", "data", "figures", "timedomain", "perturbation",
                 "harmonic"},
    "cli": {"config", "fem", "output", "data", "figures", "timedomain", "perturbation", "harmonic",
            "pipeline"},
}
ANYWHERE = {"alefsi.errors", "theory"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules():
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _targets(node, name, is_pkg):
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    if node.level:
        mod = ".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    return [mod] + [f"{mod}.{a.name}" for a in node.names]


def _resolve(t: str, known) -> set:
    """The known module that t names and every package whose __init__ importing it runs (the root
    packages alefsi/theory excepted: every module is inside one)."""
    parts = t.split(".")
    for k in range(len(parts), 0, -1):
        cand = ".".join(parts[:k])
        if cand in known:
            return {".".join(parts[:j]) for j in range(2, k + 1)}
    return set()


def _imports(name: str, path: Path, known, where="all") -> set:
    """Modules of `known` imported by the file: where="all" (top level and inside functions),
    "top" (module level only)."""
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    nodes = tree.body if where == "top" else list(ast.walk(tree))
    out = set()
    for node in nodes:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for t in _targets(node, name, is_pkg):
                out |= _resolve(t, known)
    out.discard(name)
    return out


def _graph():
    mods = _modules()
    # a package's __init__ importing its own submodules is the package's API, not a dependency of
    # those submodules; a module's edge to its own ancestor packages is what running it implies
    return {m: {t for t in _imports(m, p, mods) if not t.startswith(m + ".") and not m.startswith(t + ".")}
            for m, p in mods.items()}


def _cycles(graph):
    seen, stack, found = set(), [], []

    def visit(m):
        if m in stack:
            found.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            visit(t)
        stack.pop()

    for m in sorted(graph):
        visit(m)
    return found


def _room(m: str):
    """The room (sub-package of alefsi) of module m, None for the top-level modules and theory."""
    parts = m.split(".")
    if parts[0] != "alefsi" or len(parts) < 2 or (len(parts) == 2 and parts[1] not in LAYERS):
        return None
    return parts[1]


def test_no_import_cycles():
    graph = _graph()
    assert len(graph) > 40                          # the scan found the modules
    assert "alefsi.timedomain.solver" in graph["alefsi.timedomain.loop"]
    assert "alefsi.figures" in graph["alefsi.pipeline.report"]      # a package __init__ counts
    assert _cycles(graph) == []


def test_cycle_detector_detects_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]


def test_the_rooms_keep_their_layer_order():
    bad = []
    for m, targets in _graph().items():
        room = _room(m)
        if room is None:
            continue
        for t in targets:
            troom = _room(t)
            if t in ANYWHERE or t.startswith("theory") or troom in (None, room):
                continue
            if troom not in LAYERS[room]:
                bad.append(f"{m} -> {t}")
    assert bad == []
    assert set(LAYERS) >= {_room(m) for m in _modules() if _room(m)}   # every room is in the table


def test_few_modules_at_the_top_and_few_hidden_imports():
    top = sorted(p.name for p in (ROOT / "alefsi").glob("*.py"))
    assert len(top) <= 8, top
    mods = _modules()
    inner = []
    for m, p in mods.items():
        if not m.startswith("alefsi"):
            continue
        tree = ast.parse(p.read_text())
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    if isinstance(node, (ast.Import, ast.ImportFrom)) and any(
                            t.startswith(("alefsi", "theory")) for t in _targets(node, m, p.name == "__init__.py")):
                        inner.append(f"{m}:{node.lineno}")
    assert len(inner) <= 40, inner


def test_subpackage_inits_import_nothing():
    """Importing one module of a room runs only that room's light __init__ (alefsi.errors at most)."""
    for p in (ROOT / "alefsi").glob("*/__init__.py"):
        tree = ast.parse(p.read_text())
        own = {t for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))
               for t in _targets(n, _module_name(p), True) if t.startswith("alefsi")}
        assert own <= {"alefsi.errors", "alefsi.errors.InputError"}, (p, own)


def test_theory_imports_neither_alefsi_nor_dolfin():
    for name, path in _modules().items():
        if not name.startswith("theory"):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                for m in mods:
                    assert not m.startswith(("alefsi", "dolfin", "ufl", "mshr")), (name, m)


def test_no_function_over_100_lines():
    long = []
    for path in [*ROOT.joinpath("alefsi").rglob("*.py"), *ROOT.joinpath("theory").rglob("*.py"),
                 *ROOT.joinpath("bench").glob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 100:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert long == []
