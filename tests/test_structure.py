"""The shape of the house: imports go one way (no cycle among alefsi/ and theory/ modules, lazy
imports inside functions included), no function over 100 lines, theory/ never imports alefsi or
dolfin.  Read from the source with ast (nothing is imported)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("alefsi", "theory")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules():
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _imports(name: str, path: Path, known) -> set:
    """Modules of `known` imported anywhere in the file (top level or inside functions)."""
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = base[:len(base) - node.level + 1]
                mod = ".".join(pkg + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            # the longest known module that t names (a submodule or the package itself)
            parts = t.split(".")
            for k in range(len(parts), 0, -1):
                cand = ".".join(parts[:k])
                if cand in known:
                    if cand != name:
                        out.add(cand)
                    break
    return out


def _graph():
    mods = _modules()
    # a package's __init__ importing its own submodules is the package's API, not a dependency
    # of those submodules; submodules importing their package is what cycles are made of
    return {m: {t for t in _imports(m, p, mods) if not t.startswith(m + ".")} for m, p in mods.items()}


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


def test_no_import_cycles():
    graph = _graph()
    assert len(graph) > 20                          # the scan found the modules
    assert "alefsi.timedomain.solver" in graph["alefsi.timedomain.loop"]
    assert _cycles(graph) == []


def test_cycle_detector_detects_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]


def test_theory_imports_neither_alefsi_nor_dolfin():
    for name, path in _modules().items():
        if not name.startswith("theory"):
            continue
        text = path.read_text()
        tree = ast.parse(text)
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
