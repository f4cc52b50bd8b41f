"""Imports go one way: each package of admittance_bench imports only the layers below it.

Every module's imports are read with ``ast`` (module level and inside functions, relative imports
resolved), so a rule holds however the import is written.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import admittance_bench

PACKAGE = Path(admittance_bench.__file__).resolve().parent

# the first component under admittance_bench (a subpackage or a top-level module) -> the
# components it must not import ("*": every other component, except ALLOWED_UNDER_STAR's). A
# component without a rule (cli, suite, plugin, assets) may import any layer.
FORBIDDEN: dict[str, frozenset[str]] = {
    "errors": frozenset({"*"}),
    "robot": frozenset({"*"}),
    "episode": frozenset({"*"}),
    "gl_backend": frozenset({"*"}),
    "outputs": frozenset({"*"}),
    "kinematics": frozenset({"*"}),
    "env": frozenset(
        {"control", "config", "run", "launch", "record", "report", "metrics", "suite", "cli"}
    ),
    "control": frozenset({"env", "config", "run", "launch", "record", "report", "suite", "cli"}),
    "config": frozenset({"run", "launch", "record", "report", "suite", "cli"}),
    "metrics": frozenset({"run", "launch", "record", "report", "suite", "cli"}),
    "record": frozenset({"run", "launch", "report", "suite", "cli"}),
    "report": frozenset({"run", "launch", "record", "suite", "cli"}),
    "run": frozenset({"launch", "cli", "suite"}),
    "launch": frozenset({"cli"}),
}
# what "*" leaves allowed: nothing from the package except these
ALLOWED_UNDER_STAR: dict[str, frozenset[str]] = {
    "errors": frozenset(),
    "robot": frozenset(),
    "episode": frozenset(),
    "gl_backend": frozenset(),
    "outputs": frozenset({"errors"}),
    "kinematics": frozenset({"errors"}),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, text: str | None = None) -> list[tuple[str, bool, int]]:
    """(imported module, inside a function?, line) of every import of ``path`` (or ``text``)."""
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    local = {
        id(node)
        for fn in ast.walk(tree)
        if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef)
        for node in ast.walk(fn)
    }
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
            # `from pkg import mod` imports the submodule pkg.mod when there is one
            names = [base] + [
                f"{base}.{a.name}" for a in node.names if _is_module(f"{base}.{a.name}")
            ]
        else:
            continue
        found += [(name, id(node) in local, node.lineno) for name in names]
    return found


def _is_module(name: str) -> bool:
    if not name.startswith("admittance_bench."):
        return False
    path = PACKAGE.parent / Path(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _component(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "admittance_bench" and len(parts) > 1 else None


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_the_rules_name_components_of_the_package():
    components = {_component(_module_name(p)) for p in MODULES}
    assert {"env", "control", "config", "run", "record", "report", "kinematics"} <= components
    assert set(FORBIDDEN) <= components, "a rule for a component that does not exist"


def _violations(path: Path, text: str | None = None) -> list[str]:
    source = _component(_module_name(path))
    rules = FORBIDDEN.get(source or "", frozenset())
    bad = []
    for name, _, line in _imports(path, text):
        target = _component(name)
        if target is None or target == source:
            continue
        if target in rules or ("*" in rules and target not in ALLOWED_UNDER_STAR[source or ""]):
            bad.append(f"line {line}: {source} -> {name}")
    return bad


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_go_one_way(path):
    bad = _violations(path)
    assert not bad, f"{path.relative_to(PACKAGE)} imports against the layering: {bad}"


def test_the_checker_sees_upward_imports_however_written():
    """A module of env/ importing control/ (in a function, relative) and record/ importing run/."""
    env_module = PACKAGE / "env" / "probe.py"
    text = "def f():\n    from ..control import lqr\n    return lqr\n"
    assert _violations(env_module, text) == [
        "line 2: env -> admittance_bench.control",
        "line 2: env -> admittance_bench.control.lqr",
    ]
    text = "import admittance_bench.run.app\nfrom admittance_bench import episode\n"
    assert _violations(PACKAGE / "record" / "probe.py", text) == [
        "line 1: record -> admittance_bench.run.app"
    ]
    assert _violations(PACKAGE / "episode.py", "from admittance_bench.errors import X\n") == [
        "line 1: episode -> admittance_bench.errors"
    ]


def _module_graph() -> dict[str, set[str]]:
    """module -> the package modules it imports at module level."""
    graph: dict[str, set[str]] = {}
    for path in MODULES:
        graph[_module_name(path)] = {
            name for name, inside, _ in _imports(path) if not inside and _is_module(name)
        }
    return graph


def _reaches(graph: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, pending = set(), [start]
    while pending:
        module = pending.pop()
        if module == goal:
            return True
        if module in seen:
            continue
        seen.add(module)
        pending += graph.get(module, set())
        # importing a.b.c runs a/__init__.py and a/b/__init__.py first
        parts = module.split(".")
        pending += [".".join(parts[:i]) for i in range(2, len(parts))]
    return False


def test_no_function_local_import_hides_a_cycle():
    graph = _module_graph()
    hidden = []
    for path in MODULES:
        module = _module_name(path)
        for name, inside, line in _imports(path):
            if inside and _is_module(name) and _reaches(graph, name, module):
                hidden.append(f"{module} line {line}: {name} imports {module} back")
    assert not hidden, hidden
