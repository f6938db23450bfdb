"""The package's layering, read from the modules' imports with ``ast``.

Each module belongs to one layer (longest matching name prefix in :data:`LAYERS`); a module
may import its own layer and those below it, never one above. The module graph has no
cycles (lazy imports inside functions count: a cycle is a cycle, however late it closes).
Sizes: no source file over 800 lines, no module defining a LeafSystem over 400.
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hds_pbd"

# Lowest first. A name is a module or a package (covering what is under it).
LAYERS: tuple[tuple[str, ...], ...] = (
    # foundations: errors, safe file I/O, formatting, limits, bundled files, scores
    (
        "hds_pbd",
        "hds_pbd.errors",
        "hds_pbd.safeio",
        "hds_pbd.fmt",
        "hds_pbd.limits",
        "hds_pbd.examples",
        "hds_pbd.metrics",
        "hds_pbd.render",
        "hds_pbd.plots",
        "hds_pbd.tolerances",
    ),
    # the task model file: a planar assembly (part, fixtures, workspace, goal) as data
    ("hds_pbd.task_model",),
    # the plant's model: dimensions, kinematics, SDF, scenario, sensors, builders
    ("hds_pbd.plant",),
    # the discrete model and data formats: task, database, costs, planner and its policy,
    # recordings
    (
        "hds_pbd.task",
        "hds_pbd.planner",
        "hds_pbd.planner_policy",
        "hds_pbd.demos",
        "hds_pbd.costs",
        "hds_pbd.explain",
        "hds_pbd.recording",
    ),
    # contact-state algorithms: geometry, formations, monitors, and reading demonstrations
    ("hds_pbd.contact", "hds_pbd.interpreter"),
    # continuous control: the command, the control law, command synthesis
    ("hds_pbd.control",),
    # the LeafSystems of the HDS blocks
    ("hds_pbd.systems",),
    # the stations: diagrams composed from plant, sensors and blocks
    ("hds_pbd.station",),
    # what runs a station: demonstrations, teleoperation, closed-loop execution
    (
        "hds_pbd.demonstration",
        "hds_pbd.demonstrator",
        "hds_pbd.teleop",
        "hds_pbd.learning",
        "hds_pbd.execution",
    ),
    # Monte Carlo experiments and their report
    ("hds_pbd.experiment",),
    # the command line
    ("hds_pbd.cli",),
)

# Modules kept under an old name for code that still imports it: each may import its new
# home (and nothing else of the package), whatever the layers say.
ALIASES: dict[str, str] = {
    "hds_pbd.control.diagram": "hds_pbd.station.hybrid_control",
    "hds_pbd.execute_cli": "hds_pbd.cli.execute",
    "hds_pbd.monitor_cli": "hds_pbd.cli.monitor",
    "hds_pbd.experiment.cli": "hds_pbd.cli.experiment",
}

# Old names that a module forwards to their new home on first use (a module __getattr__),
# the arrow the only one allowed up the layers: (module, the home it forwards to).
FORWARDS: set[tuple[str, str]] = {
    ("hds_pbd.demonstrator", "hds_pbd.cli.demonstrate"),
    ("hds_pbd.interpreter", "hds_pbd.cli.learn"),
}

# LeafSystem modules allowed over the 400-line limit: none. A system's decisions belong in
# a pure step over frozen state below it (as hds_pbd.control.dec_policy and
# hds_pbd.planner_policy are for the Discrete Event Controller and the planner).
LEAF_SYSTEM_SIZE_EXEMPT: set[str] = set()

MAX_LINES = 800
MAX_LEAF_SYSTEM_LINES = 400


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@cache
def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imported(name: str, path: Path, tree: ast.Module) -> set[str]:
    """The package's modules that ``name`` imports, anywhere in its body."""
    modules = _modules()
    found: set[str] = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                if path.name != "__init__.py":
                    base = base[:-1]
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            targets = [module]
            targets += [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in modules]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name and target.split(".")[0] == "hds_pbd":
                found.add(target)
    return found


@cache
def _graph() -> dict[str, frozenset[str]]:
    graph = {}
    for name, path in _modules().items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        deps = _imported(name, path, tree)
        graph[name] = frozenset(d for d in deps if (name, d) not in FORWARDS)
    return graph


def _layer(name: str) -> int:
    best, best_len = None, -1
    for i, members in enumerate(LAYERS):
        for member in members:
            if (name == member or name.startswith(member + ".")) and len(member) > best_len:
                best, best_len = i, len(member)
    assert best is not None, f"{name} is in no layer: add it to LAYERS"
    return best


def test_every_module_has_a_layer():
    for name in _modules():
        _layer(name)


def test_no_import_runs_up_the_layers():
    upward = []
    for name, deps in _graph().items():
        if name in ALIASES:
            assert deps <= {ALIASES[name]}, f"alias {name} imports {sorted(deps)}"
            continue
        for dep in deps:
            if _layer(dep) > _layer(name):
                upward.append(f"{name} (layer {_layer(name)}) -> {dep} (layer {_layer(dep)})")
    assert not upward, "imports from a lower layer to a higher one:\n" + "\n".join(upward)


def test_no_import_cycles():
    graph = {name: deps - set(ALIASES) for name, deps in _graph().items() if name not in ALIASES}
    # Tarjan's strongly connected components, iteratively
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    cycles: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in graph:
                    continue
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        cycles.append(sorted(component))
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def _defines_leaf_system(tree: ast.Module) -> bool:
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            for base in node.bases:
                if (isinstance(base, ast.Name) and base.id == "LeafSystem") or (
                    isinstance(base, ast.Attribute) and base.attr == "LeafSystem"
                ):
                    return True
    return False


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_size(name):
    path = _modules()[name]
    text = path.read_text(encoding="utf-8")
    lines = text.count("\n")
    assert lines <= MAX_LINES, f"{path.name}: {lines} lines > {MAX_LINES}"
    if name not in LEAF_SYSTEM_SIZE_EXEMPT and _defines_leaf_system(ast.parse(text)):
        assert lines <= MAX_LEAF_SYSTEM_LINES, (
            f"{path.name} defines a LeafSystem: {lines} lines > {MAX_LEAF_SYSTEM_LINES}"
        )


def test_layer_table_names_real_modules():
    modules = _modules()
    for members in LAYERS:
        for member in members:
            assert member in modules, f"LAYERS names {member}, which is not a module"
    for old, new in [*ALIASES.items(), *FORWARDS]:
        assert old in modules and new in modules, (old, new)


def test_every_package_is_listed_for_the_wheel():
    tomllib = pytest.importorskip("tomllib")
    pyproject = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(pyproject["tool"]["setuptools"]["packages"]) - {"hds_pbd.models"}
    packages = {_module_name(p) for p in PACKAGE.rglob("__init__.py")}
    assert packages == listed, f"add to pyproject.toml's packages: {sorted(packages - listed)}"


@pytest.mark.parametrize(("name", "home"), sorted(FORWARDS))
def test_forwards_import_their_home_only_on_first_use(name, home):
    path = _modules()[name]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    (forward,) = [
        n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "__getattr__"
    ]
    inside = _imported(name, path, ast.Module(body=forward.body, type_ignores=[]))
    rest = ast.Module(body=[n for n in tree.body if n is not forward], type_ignores=[])
    assert home in inside, f"{name}.__getattr__ does not import {home}"
    assert home not in _imported(name, path, rest), f"{name} imports {home} elsewhere"


def test_no_test_takes_code_from_scripts():
    """Library code lives in the package: no test puts ``scripts/`` on ``sys.path`` to
    import from it (a test may run a script as a program)."""
    offenders = [
        p.name
        for p in sorted(PACKAGE.parent.joinpath("tests").glob("*.py"))
        if re.search(r"sys\.path\.(insert|append)\([^\n]*scripts", p.read_text())
    ]
    assert offenders == []
