"""The layer graph of docs/architecture.md §2, stated as data, and every import checked against it.

Every import counts: module level, inside a function, under `if TYPE_CHECKING:`. A relative
import is resolved against its module's package; `from pkg import name` names the module
`pkg.name` when there is one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "swarm_nav"

# Which swarm_nav layers each layer may import (its own modules always). A layer is a
# subpackage, or a top-level module of the package (`resources`, `testhold`).
ALLOWED: dict[str, frozenset[str]] = {
    "core": frozenset(),
    "stats": frozenset(),
    "resources": frozenset(),
    "testhold": frozenset({"core"}),  # the test-only trial hold (docs/testing.md)
    "controllers": frozenset({"core"}),
    "world": frozenset({"core"}),
    "record": frozenset({"core"}),
    "hardware": frozenset({"core", "world"}),
    "nodes": frozenset({"core", "controllers", "world", "hardware", "record", "testhold"}),
    "experiment": frozenset({"core", "controllers", "world", "record", "stats", "testhold"}),
    "analysis": frozenset({"core", "record", "stats"}),
    "tools": frozenset({"core", "record", "stats", "nodes", "experiment", "analysis"}),
}
IMPORTABLE_FROM_ANYWHERE = frozenset({"resources"})
# Single modules allowed one edge more than their layer: the warm launcher forks robot
# processes that run robot_node.main (the in-process backend, its bag and the sweep stay free
# of the adapters).
EXTRA_EDGES: dict[str, frozenset[str]] = {
    "swarm_nav.experiment.launcher": frozenset({"swarm_nav.nodes.robot_node"}),
}
# The process backend (the trial's node processes, their supervision, launcher and ROS domains):
# the backend-neutral trial (spec, options, trial.json) and the in-process backend reach none
# of it, import after import, so an in-process trial loads no process machinery.
PROCESS_BACKEND = frozenset({"swarm_nav.experiment.processes", "swarm_nav.experiment.supervisor",
                             "swarm_nav.experiment.launcher", "swarm_nav.experiment.domains"})
BACKEND_NEUTRAL = ("swarm_nav.experiment.trial", "swarm_nav.experiment.inprocess")
# The layers whose modules import no rclpy and no ROS message package themselves. Only nodes/
# and tools/ talk to the middleware.
PURE = frozenset(ALLOWED) - {"nodes", "tools"}
MIDDLEWARE_ROOTS = frozenset({"rclpy", "rmw", "rosidl_runtime_py", "rosidl_parser",
                              "rosidl_generator_py", "rosgraph_msgs", "builtin_interfaces"})


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def all_modules() -> dict[str, Path]:
    modules = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
    assert len(modules) > 50, "the walker found too few modules"
    return modules


MODULES = all_modules()


def imported_modules(path: Path, source: str | None = None,
                     known: dict[str, Path] = MODULES) -> set[str]:
    """Absolute names of every module `path` imports, anywhere in the file."""
    tree = ast.parse(path.read_text() if source is None else source, filename=str(path))
    own = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: against the package of the module
                base = own[: len(own) - node.level]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            submodules = {f"{module}.{alias.name}" for alias in node.names} & set(known)
            # `from pkg import module` imports that module; `from module import name` the module
            names.update(submodules or {module})
    return names


def layer_of(module: str) -> str | None:
    """The swarm_nav layer of a module name, None outside the package."""
    parts = module.split(".")
    if parts[0] != "swarm_nav":
        return None
    return parts[1] if len(parts) > 1 else "swarm_nav"


def is_middleware(module: str) -> bool:
    root = module.split(".")[0]
    return root in MIDDLEWARE_ROOTS or root.endswith(("_msgs", "_interfaces"))


def layer_violations(module: str, imports: set[str]) -> list[str]:
    own = layer_of(module)
    bad = []
    for target in sorted(imports):
        layer = layer_of(target)
        if own in PURE and is_middleware(target):
            bad.append(f"{target} (middleware in a pure layer)")
        elif layer is not None and layer != own and layer not in IMPORTABLE_FROM_ANYWHERE \
                and layer not in ALLOWED.get(own, ()) \
                and target not in EXTRA_EDGES.get(module, ()):
            bad.append(f"{target} ({own} may not import {layer})")
    return bad


def test_every_layer_is_in_the_graph() -> None:
    layers = {layer_of(m) for m in MODULES} - {"swarm_nav"}
    assert layers == set(ALLOWED), f"layers not in the graph: {layers ^ set(ALLOWED)}"
    for layer, allowed in ALLOWED.items():
        assert allowed <= set(ALLOWED), (layer, allowed - set(ALLOWED))


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m != "swarm_nav"))
def test_module_imports_follow_the_layer_graph(module: str) -> None:
    bad = layer_violations(module, imported_modules(MODULES[module]))
    assert not bad, f"{module} imports {bad}"


def import_graph() -> dict[str, set[str]]:
    return {m: {t for t in imported_modules(p) if t in MODULES and t != m}
            for m, p in MODULES.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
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
    assert not cycles(import_graph())


def reached(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module `start` imports, directly or through others."""
    seen: set[str] = set()
    todo = [start]
    while todo:
        for w in graph.get(todo.pop(), ()):
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


@pytest.mark.parametrize("module", BACKEND_NEUTRAL)
def test_the_in_process_side_reaches_no_process_backend(module: str) -> None:
    assert set(MODULES) >= PROCESS_BACKEND, PROCESS_BACKEND - set(MODULES)
    assert not reached(import_graph(), module) & PROCESS_BACKEND


def test_only_one_world_module_imports_pymunk() -> None:
    users = sorted(m for m, p in MODULES.items()
                   if any(t.split(".")[0] == "pymunk" for t in imported_modules(p)))
    assert users == ["swarm_nav.world.physics"], users


# --- the checks check what they must --------------------------------------------------------

@pytest.mark.parametrize(
    ("as_if", "source", "expected"),
    [
        ("core/probe.py", "import rclpy\n", True),
        ("core/probe.py", "def f():\n    from rclpy.node import Node\n", True),
        ("world/probe.py", "import swarm_nav_msgs.msg\n", True),
        ("record/probe.py", "from geometry_msgs.msg import Twist\n", True),
        ("experiment/probe.py", "from builtin_interfaces.msg import Time\n", True),
        ("core/probe.py", "from swarm_nav.nodes import world_node\n", True),
        ("core/probe.py", "from ..nodes import robot_node\n", True),
        ("nodes/probe.py", "from swarm_nav.tools import msg_yaml\n", True),
        ("nodes/probe.py", "from swarm_nav.tools.msg_yaml import message_class\n", True),
        ("experiment/probe.py", "def f():\n    from swarm_nav.analysis import metrics\n", True),
        ("experiment/probe.py", "from ..analysis.stats import summarize\n", True),
        ("analysis/probe.py", "from swarm_nav.experiment import sweep\n", True),
        ("core/probe.py", "import numpy as np\n", False),
        ("core/probe.py", "from .types import Role\n", False),
        ("nodes/probe.py", "import rclpy\nfrom swarm_nav.record import cdr\n", False),
        ("tools/probe.py", "from swarm_nav.nodes import qos\n", False),
        ("experiment/probe.py", "from swarm_nav.stats.summary import summarize\n", False),
        ("experiment/probe.py", "from swarm_nav.nodes import robot_node\n", True),
        ("experiment/launcher.py", "def f():\n    from swarm_nav.nodes import robot_node\n", False),
        ("experiment/launcher.py", "from swarm_nav.nodes import world_node\n", True),
        ("world/probe.py", "from swarm_nav.resources import config_dir\n", False),
    ],
)
def test_the_layer_check_flags_what_it_must(as_if: str, source: str, expected: bool) -> None:
    path = PACKAGE / as_if
    module = module_name(path)
    assert bool(layer_violations(module, imported_modules(path, source))) is expected


def test_the_cycle_finder_finds_cycles() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set(), "c": {"b"}}) == []


def test_reached_follows_imports_through_other_modules() -> None:
    assert reached({"a": {"b"}, "b": {"c"}, "c": set(), "d": {"a"}}, "a") == {"b", "c"}
    assert reached({"a": {"b"}, "b": {"a"}}, "a") == {"a", "b"}


def test_the_walker_sees_function_level_and_relative_imports() -> None:
    path = PACKAGE / "experiment" / "probe.py"
    source = ("from __future__ import annotations\nfrom typing import TYPE_CHECKING\n"
              "if TYPE_CHECKING:\n    from ..core import types\n"
              "def f():\n    from . import sweep\n    import swarm_nav.world.world\n")
    assert imported_modules(path, source) >= {
        "swarm_nav.core.types", "swarm_nav.experiment.sweep", "swarm_nav.world.world"}
