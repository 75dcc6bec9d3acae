"""The import statements of the gaas_ros package, read with ast (nothing is imported).

Every `import` and `from … import` counts, at module level and inside functions, except those under
`if TYPE_CHECKING:` (they never run).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

from paths import ROOT

PACKAGE_DIR = ROOT / "gaas_ros" / "gaas_ros"
PACKAGE = "gaas_ros"


@dataclass(frozen=True)
class Import:
    source: str          # importing module, e.g. gaas_ros.core.lqr
    target: str          # imported module: gaas_ros.core.synthesis, or a top-level name such as numpy
    line: int
    local: bool          # inside a function (runs when called)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE_DIR.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def _walk(node: ast.AST, local: bool = False):
    """(import node, inside a function?) for every import that can run."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child):
            for other in child.orelse:
                yield from _walk(other, local)
            continue
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child, local
        yield from _walk(child, local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))


def imports() -> list[Import]:
    """Every import of the package; internal targets resolved to the module file they load."""
    known = modules()
    out = []
    for name, path in known.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node, local in _walk(tree):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                # `from .core import certificate` loads gaas_ros.core.certificate; `from .x import f` loads x.
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod for a in node.names]
            for t in dict.fromkeys(targets):
                if not t.startswith(PACKAGE + ".") and t != PACKAGE:
                    t = t.split(".")[0]
                elif t not in known:      # `import gaas_ros.core.x.y`: the longest known prefix
                    while t not in known and "." in t:
                        t = t.rpartition(".")[0]
                out.append(Import(name, t, node.lineno, local))
    return out


def dynamic_imports() -> list[tuple[str, int, str | None]]:
    """Every importlib.import_module / __import__ call: (module, line, the name if a literal, else None)."""
    out = []
    for name, path in modules().items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            if called in ("import_module", "__import__"):
                arg = node.args[0] if node.args else None
                literal = arg.value if isinstance(arg, ast.Constant) and isinstance(arg.value, str) else None
                out.append((name, node.lineno, literal))
    return out


def internal_graph() -> dict[str, set[str]]:
    known = modules()
    graph: dict[str, set[str]] = {m: set() for m in known}
    for imp in imports():
        if imp.target in known and imp.target != imp.source:
            graph[imp.source].add(imp.target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def third_party() -> dict[str, list[str]]:
    """Top-level names imported from outside the package and the standard library → importing modules."""
    import sys

    out: dict[str, list[str]] = {}
    for imp in imports():
        top = imp.target.split(".")[0]
        if top == PACKAGE or top in sys.stdlib_module_names or top == "__future__":
            continue
        out.setdefault(top, []).append(f"{imp.source}:{imp.line}")
    return out
