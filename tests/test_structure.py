"""The house's shape stays true: no import cycle among keyposes' modules (function-level
imports included), no module above MAX_LINES lines, no import of another module's _name.

Read from the source with ``ast`` (nothing imported), so a cycle that only a call would
close, like cli/explain.py <-> cli/run.py through a function-level import, is seen too.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "keyposes"
# The house rule is "a module over ~450 lines must be mended in the same change".
MAX_LINES = 450
# Over the limit, to be split (none now: the lazy DP's kernel was the last, split 2026-12-24); a
# module here that falls under the limit fails the test, so the list only shrinks.
PENDING: set[str] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules) -> set[str]:
    """The keyposes modules ``name`` imports anywhere in its file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # "from keyposes.batch import store" imports the module keyposes.batch.store
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:  # keyposes.io.bvh.load_bvh -> .bvh
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def _private_imports(name: str, path: Path, modules) -> list[str]:
    """``from keyposes.x import _y`` where _y is a name (not a module) of another module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and \
                (node.module or "").startswith("keyposes"):
            for a in node.names:
                dunder = a.name.startswith("__") and a.name.endswith("__")
                if a.name.startswith("_") and not dunder and \
                        f"{node.module}.{a.name}" not in modules:
                    bad.append(f"{name}: from {node.module} import {a.name}")
    return bad


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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


def test_no_import_cycle():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert _cycles(graph) == []


def test_the_cycle_check_sees_a_function_level_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_above_the_limit():
    long = {name: n for name, path in _modules().items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert {name: n for name, n in long.items() if name not in PENDING} == {}
    assert set(long) == PENDING, "split: drop the modules now under the limit from PENDING"


def test_no_import_of_another_modules_private_name():
    modules = _modules()
    assert [b for name, path in modules.items()
            for b in _private_imports(name, path, modules)] == []


def test_command_line_defaults_are_read_not_written():
    """A command-line option's default is a name (from _defaults, or a constant of the
    command), never a number or string written again beside the library's."""
    written = []
    for path in sorted((PACKAGE / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "add_argument"):
                continue
            for kw in node.keywords:
                v = kw.value
                literal = (isinstance(v, ast.Constant) and v.value not in (None, False, True)
                           or isinstance(v, ast.List | ast.Tuple) and v.elts)
                if kw.arg == "default" and literal:
                    written.append(f"{path.name}:{node.lineno}: {ast.unparse(v)}")
    assert written == []
