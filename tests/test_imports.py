"""No import cycles inside ``hdgis/``.

Static: every module under hdgis/ is parsed with :mod:`ast`, its imports of other hdgis
modules become edges of a graph, and a strongly connected component of more than one
module is a cycle. Two graphs are checked:

* **module-level imports**: statements at the top of a module, also inside a
  module-level ``if``/``try``/``with``, but not in ``if TYPE_CHECKING:`` blocks (never
  run). A cycle here is what breaks an import (a name asked for before it is defined).
* **all imports**, also those inside functions (the lazy imports that keep
  ``hdgis CMD --help`` fast). A cycle here imports fine but ties two modules into one
  (``hdgis.layers`` <-> ``hdgis.xodr``, ``simulate.world`` <-> ``scanner``,
  ``xodr.objects`` <-> ``xodr.road`` were all of this kind); it is refused too.

Importing ``hdgis.a.b`` runs ``hdgis/a/__init__.py`` first, so that import is also an
edge to ``hdgis.a``, except from inside ``hdgis.a`` itself (its package is already being
imported). An explicit ``from hdgis.a import name`` of a name defined in the package's
``__init__`` is an edge to ``hdgis.a`` wherever it stands.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hdgis"


def module_name(path: Path, root: Path = PACKAGE) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _module_level(body: list[ast.stmt]):
    """The import statements that run when the module is imported."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            if not _is_type_checking(node.test):
                yield from _module_level(node.body)
            yield from _module_level(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, node.orelse, node.finalbody, *(h.body for h in node.handlers)):
                yield from _module_level(block)
        elif isinstance(node, ast.With):
            yield from _module_level(node.body)


def _anywhere(node: ast.AST):
    """Every import statement under ``node``, in functions too, outside TYPE_CHECKING blocks."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child
        elif isinstance(child, ast.If) and _is_type_checking(child.test):
            for other in child.orelse:
                yield from _anywhere(ast.Module(body=[other], type_ignores=[]))
        else:
            yield from _anywhere(child)


def imports_of(name: str, is_package: bool, tree: ast.Module, modules: set[str],
               lazy: bool = False) -> set[str]:
    """The hdgis modules that module ``name`` imports, at module level (with ``lazy``:
    anywhere), resolved to the modules that exist: ``from hdgis.x import y`` is
    ``hdgis.x.y`` when that is a module, else ``hdgis.x``."""
    package = name if is_package else name.rpartition(".")[0]
    found: set[str] = set()
    for node in (_anywhere(tree) if lazy else _module_level(tree.body)):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                       for alias in node.names]
        for target in targets:
            while target and target not in modules:  # `import hdgis.x.y` names hdgis.x.y
                target = target.rpartition(".")[0]
            if target.startswith("hdgis"):
                found.add(target)
    found.discard(name)
    return found


def import_graph(root: Path = PACKAGE, lazy: bool = False) -> dict[str, set[str]]:
    """hdgis module -> the hdgis modules its module-level imports (with ``lazy``: all its
    imports) run, packages included: importing ``hdgis.a.b`` runs ``hdgis/a/__init__.py``."""
    files = {module_name(path, root): path for path in sorted(root.rglob("*.py"))}
    modules = set(files)
    graph = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges = imports_of(name, path.name == "__init__.py", tree, modules, lazy)
        for target in list(edges):  # importing a submodule first imports its packages
            parent = target.rpartition(".")[0]
            while parent and parent != name and not name.startswith(parent + "."):
                edges.add(parent)
                parent = parent.rpartition(".")[0]
        graph[name] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan, iterative).

    >>> cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}})
    [['a', 'b']]
    >>> cycles({"a": {"b"}, "b": set()})
    []
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in graph:
                    continue
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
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
    return sorted(found)


@pytest.mark.parametrize("lazy", [False, True], ids=["module-level", "with-function-level"])
def test_no_import_cycle_inside_hdgis(lazy: bool) -> None:
    graph = import_graph(lazy=lazy)
    assert len(graph) > 50  # the whole package was read, not an empty folder
    assert not cycles(graph), f"import cycles ({'all' if lazy else 'module-level'} imports): " + "; ".join(
        " <-> ".join(component) for component in cycles(graph))


def test_the_check_sees_a_cycle(tmp_path: Path) -> None:
    """A planted two-module cycle (one side a relative ``from . import``) is found; a
    lazy import inside a function is an edge of the second graph only, and a
    TYPE_CHECKING import of neither."""
    package = tmp_path / "hdgis"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("from hdgis.sub.b import B\n")
    (package / "sub" / "a.py").write_text("from . import b\nA = 1\n")
    (package / "sub" / "b.py").write_text("from hdgis.sub.a import A\nB = A\n")
    (package / "lazy.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import hdgis.other\n"
        "def f():\n    import hdgis.other\n")
    (package / "other.py").write_text("import hdgis.lazy\n")
    graph = import_graph(package)
    assert graph["hdgis.sub.a"] == {"hdgis.sub.b"}  # its own package is already importing
    assert graph["hdgis.lazy"] == set()
    assert cycles(graph) == [["hdgis.sub.a", "hdgis.sub.b"]]
    with_lazy = import_graph(package, lazy=True)
    assert with_lazy["hdgis.lazy"] == {"hdgis.other"}  # the function's import, not TYPE_CHECKING's
    assert cycles(with_lazy) == [["hdgis.lazy", "hdgis.other"], ["hdgis.sub.a", "hdgis.sub.b"]]


@pytest.mark.parametrize("statement, expected", [
    ("from hdgis.sub import a", {"hdgis.sub.a", "hdgis.sub"}),
    ("from hdgis.sub.a import A", {"hdgis.sub.a", "hdgis.sub"}),
    ("import hdgis.sub.a as a", {"hdgis.sub.a", "hdgis.sub"}),
    ("from .sub import a", {"hdgis.sub.a", "hdgis.sub"}),
    ("import numpy", set()),
])
def test_imports_are_resolved_to_modules(tmp_path: Path, statement: str, expected: set[str]) -> None:
    package = tmp_path / "hdgis"
    (package / "sub").mkdir(parents=True)
    for path in (package / "__init__.py", package / "sub" / "__init__.py", package / "sub" / "a.py"):
        path.write_text("")
    (package / "user.py").write_text(statement + "\n")
    assert import_graph(package)["hdgis.user"] - {"hdgis"} == expected
