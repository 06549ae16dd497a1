"""The package's imports point one way: down its layers (test/layers.py, docs/layers.md), with no cycles.

The imports are read from the source with ast. A module imports its own layer or lower ones; every
import counts, those inside functions too; only the body of ``if __name__ == '__main__':`` is left
out (running a module as a script is not importing it).
"""

from __future__ import annotations

import ast
from pathlib import Path

from test.layers import LAYERS, ONLY, SIBLINGS

PACKAGE = Path(__file__).resolve().parents[1] / 'crane_wind_sim'
NAME = PACKAGE.name

KNOWN: dict[tuple[str, str], str] = {
}
"""Imports against the rules that are being removed (by work in progress), with why they are allowed now."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob('*.py'))}


def _is_main_block(node: ast.AST) -> bool:
    if not isinstance(node, ast.If) or not isinstance(node.test, ast.Compare):
        return False
    left, right = node.test.left, node.test.comparators
    return isinstance(left, ast.Name) and left.id == '__name__' and any(
        isinstance(c, ast.Constant) and c.value == '__main__' for c in right)


def _nodes(tree: ast.AST) -> list[ast.AST]:
    """Return every node of tree but those inside an ``if __name__ == '__main__':`` block."""
    out, todo = [], [tree]
    while todo:
        node = todo.pop()
        if _is_main_block(node):
            continue
        out.append(node)
        todo.extend(ast.iter_child_nodes(node))
    return out


def _imports(module: str) -> set[str]:
    """Return the package's modules that module imports (a module, else the package it names)."""
    path = MODULES[module]
    package = module if path.name == '__init__.py' else module.rpartition('.')[0]
    out: set[str] = set()
    for node in _nodes(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.') if package else []
                base = base[:len(base) - node.level + 1]
                stem = '.'.join([*base, *([node.module] if node.module else [])])
            else:
                if not (node.module == NAME or (node.module or '').startswith(f'{NAME}.')):
                    continue
                stem = (node.module or '').removeprefix(NAME).lstrip('.')
            targets = [f'{stem}.{a.name}'.lstrip('.') for a in node.names]
            targets = [t if t in MODULES else stem for t in targets]
        else:
            continue
        for target in targets:
            if target == NAME or target.startswith(f'{NAME}.'):
                target = target.removeprefix(NAME).lstrip('.')
            if target in MODULES and target != module:
                out.add(target)
    return out


GRAPH = {m: _imports(m) for m in MODULES}


def _group(module: str) -> str:
    return module.split('.', maxsplit=1)[0]


def _violations() -> list[str]:
    out = []
    for module, targets in sorted(GRAPH.items()):
        mine = _group(module)
        for target in sorted(targets):
            theirs = _group(target)
            if (module, target) in KNOWN:
                continue
            if mine in ONLY and theirs not in ONLY[mine]:
                out.append(f'{module} imports {target}: {mine} imports only {sorted(ONLY[mine])}')
            elif LAYERS[theirs] > LAYERS[mine]:
                out.append(f'{module} (layer {LAYERS[mine]}) imports {target} (layer {LAYERS[theirs]})')
            elif mine != theirs and {mine, theirs} <= SIBLINGS:
                out.append(f'{module} imports {target}: {mine}/ and {theirs}/ do not import each other')
    return out


def _cycles() -> list[list[str]]:
    """Return the strongly connected components of more than one module (Tarjan), known imports left out."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
            if (v, w) in KNOWN:
                continue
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

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return found


def test_every_module_has_a_layer() -> None:
    """A new top-level module or subpackage must be given its place in test/layers.py."""
    assert sorted({_group(m) for m in MODULES} - set(LAYERS)) == []


def test_the_layers_are_the_directories() -> None:
    """Every subpackage is a group of the table, and the modules at the top are few and low (layers 0-2)."""
    subpackages = {p.name for p in PACKAGE.iterdir() if (p / '__init__.py').is_file()}
    top = {p.stem for p in PACKAGE.glob('*.py')} - {'__init__', '__main__'}
    assert subpackages <= set(LAYERS), sorted(subpackages - set(LAYERS))
    assert all(LAYERS[m] <= 2 for m in top), sorted(m for m in top if LAYERS[m] > 2)


def test_the_graph_is_read() -> None:
    """The reader sees relative, absolute and function-level imports (a check of the checker)."""
    assert 'core.load' in GRAPH['core.kernel']  # from .load import ...
    assert 'errors' in GRAPH['core.params']  # from ..errors import ParameterError
    assert 'bag.play' in GRAPH['app.play']  # inside a function: from ..bag.play import ...
    assert 'ros.convert' in GRAPH['testing.probe']  # inside a function too
    assert 'ros.node' in GRAPH['ros.executable']  # inside a function: from .node import CraneSimNode
    assert 'ros.executable' not in GRAPH['ros.node']  # the executable imports the node, not the other way
    assert 'app.cli' in GRAPH['__main__']


def test_imports_point_down_the_layers() -> None:
    """No module imports a layer above its own, and the core and the controllers stay by themselves."""
    assert _violations() == []


def test_no_import_cycles() -> None:
    """No set of modules imports itself round (but for the KNOWN imports being removed)."""
    assert _cycles() == []


def test_the_known_exceptions_still_exist() -> None:
    """An exception that is gone must leave KNOWN, so that it cannot come back unseen."""
    assert [k for k in KNOWN if k[1] not in GRAPH[k[0]]] == []
