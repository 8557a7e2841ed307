"""The architecture as the tree shows it: no import cycles among the modules of sitcalc and
motion (imports inside functions count: a lazy import hides a cycle, it does not remove it),
sitcalc never imports motion, the README's layout names every package, no module is over 800
lines, no module takes a `_private` name from another, and no function is more complex than
a reader can hold (radon's cyclomatic complexity at most 25; ruff's C901, which counts lower,
holds the same limit in .ci/run)."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOPS = ("sitcalc", "motion")


def _modules() -> dict[str, Path]:
    out = {}
    for top in TOPS:
        for path in (ROOT / top).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    return skip


def import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports anywhere in its body (`if TYPE_CHECKING:`
    blocks aside: they never run). `from P import name` counts P, and P.name if that is a
    module."""
    modules = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            graph[name] |= {t for t in targets if t in modules and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles() -> None:
    found = cycles(import_graph())
    assert found == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_cycle_finder_finds_a_cycle_hidden_in_a_function() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_sitcalc_never_imports_motion() -> None:
    graph = import_graph()
    wrong = sorted(f"{m} -> {t}" for m, targets in graph.items() if m.startswith("sitcalc")
                   for t in targets if t.startswith("motion"))
    assert wrong == []


def test_the_readme_layout_names_every_package() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = readme[readme.index("## Layout"):]
    layout = layout[: layout.index("```", layout.index("```") + 3)]
    packages = sorted({
        init.parent.relative_to(ROOT).parts
        for top in TOPS for init in (ROOT / top).rglob("__init__.py")
    })
    missing = []
    for parts in packages:
        if len(parts) == 1:
            pattern = rf"^{parts[0]}/"
        else:  # a subpackage: indented under its top, `name/` (or `a/, name/`)
            pattern = rf"^ +(?:\S+/, )?{re.escape(parts[-1])}/"
        if not re.search(pattern, layout, re.MULTILINE):
            missing.append("/".join(parts))
    assert missing == [], f"README's layout does not name {missing}"


# Modules of at most this many lines: a longer one holds more than one concern (issue 28).
MAX_MODULE_LINES = 800


def test_no_module_is_over_the_line_limit() -> None:
    long = sorted(
        f"{path.relative_to(ROOT).as_posix()} ({lines} lines)"
        for path in _modules().values()
        if (lines := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    )
    assert long == [], f"modules over {MAX_MODULE_LINES} lines: {long}"


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_imports(module: str, source: str, modules: set[str]) -> list[str]:
    """The `_private` names `module` takes from another project module: `from M import _x`,
    and `M._x` where `M` is a module it imported (`import M [as m]`, `from P import M`).
    Imports inside functions and `if TYPE_CHECKING:` blocks count too."""
    tree = ast.parse(source)
    found: list[str] = []
    aliases: dict[str, str] = {}  # local name -> the project module it stands for
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in modules and alias.name != module:
                    if alias.asname:
                        aliases[alias.asname] = alias.name
                    elif "." not in alias.name:
                        aliases[alias.name] = alias.name
        elif isinstance(node, ast.ImportFrom) and node.module in modules and not node.level:
            if node.module == module:
                continue
            for alias in node.names:
                if _is_private(alias.name):
                    found.append(f"{module}: from {node.module} import {alias.name}")
                elif f"{node.module}.{alias.name}" in modules:
                    aliases[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and _is_private(node.attr)):
            found.append(f"{module}: {aliases[node.value.id]}.{node.attr}")
    return sorted(set(found))


def test_no_module_imports_a_private_name_from_another() -> None:
    modules = _modules()
    found = [line for name, path in sorted(modules.items())
             for line in private_imports(name, path.read_text(encoding="utf-8"), set(modules))]
    assert found == [], "private names used across modules: " + "; ".join(found)


def test_the_private_import_finder_finds_them() -> None:
    modules = {"a", "a.b", "c"}
    source = """
import c
import a.b as ab
from a import b
from a.b import _hidden, shown, __version__

def f():
    from c import _lazy
    return c._x, ab._y, b._z, c.public, _own
"""
    assert private_imports("m", source, modules) == [
        "m: a.b._y", "m: a.b._z", "m: c._x",
        "m: from a.b import _hidden", "m: from c import _lazy",
    ]
    assert private_imports("c", "from c import _self\n", modules) == []


MAX_COMPLEXITY = 25


def _functions(source: str) -> list[tuple[str, int]]:
    """(name, complexity) of every function, method and closure in `source` (radon)."""
    from radon.complexity import cc_visit

    # radon lists a top-level class's methods both in the class and beside it; an inner
    # class's methods only in the class: each block is counted once, by where it starts
    found: dict[tuple[str, int], int] = {}
    todo = list(cc_visit(source))
    while todo:
        block = todo.pop()
        if hasattr(block, "methods"):  # a class: its methods and inner classes
            todo.extend(block.methods)
            todo.extend(getattr(block, "inner_classes", []))
            continue
        found[(block.fullname, block.lineno)] = block.complexity
        todo.extend(getattr(block, "closures", []))
    return [(name, complexity) for (name, _line), complexity in sorted(found.items())]


def test_no_function_above_the_complexity_limit() -> None:
    over = [f"{name}.{function} ({complexity})"
            for name, path in sorted(_modules().items())
            for function, complexity in _functions(path.read_text(encoding="utf-8"))
            if complexity > MAX_COMPLEXITY]
    assert over == [], f"functions above complexity {MAX_COMPLEXITY}: {over}"


def test_the_complexity_measure_sees_methods_and_closures() -> None:
    branches = "".join(f"        if x == {i}:\n            return {i}\n" for i in range(30))
    source = ("class C:\n    def m(self, x):\n" + branches + "        return -1\n"
              "def outer():\n    def inner(x):\n" + branches + "        return -1\n"
              "    return inner\n")
    found = _functions(source)
    assert ("C.m", 31) in found
    assert [c for _name, c in found].count(31) == 2 and len(found) == 3  # m, outer, inner
