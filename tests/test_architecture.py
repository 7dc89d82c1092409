"""The import direction of the README's architecture diagram, read from the code: which layer may import
which, and no cycle between modules (imports inside functions count: that is where cycles hid)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PACKAGES = ("cdpr", "fmus", "ssp", "orchestrator")

# layer -> the layers it may import (itself included where its modules import each other)
ALLOWED = {
    "cdpr": {"cdpr"},
    "fmus": {"fmus", "cdpr"},
    "fmus.build": {"fmus", "cdpr"},  # the packager (reads the robot it builds for): the one part of fmus/ the engine may import
    "ssp": set(),
    "engine": {"engine", "ssp", "fmus.build"},
    "analyses": {"analyses", "engine", "cdpr"},
    "studies": {"studies", "analyses", "engine", "cdpr", "fmus", "fmus.build", "ssp"},
    "cli": {"engine", "analyses", "studies", "cdpr"},
    "testing": {"testing", "engine", "ssp", "fmus.build", "cdpr"},   # the pytest plugin and what it gives tests
}
LEAVES = ("cli", "testing")   # layers nothing outside them imports


def layer(module):
    """The layer of a dotted module name: the engine is ``orchestrator`` less its sub-packages, and
    ``fmus.build`` a layer of its own, and so are the pytest plugin and the package it gives tests."""
    parts = module.split(".")
    if parts[0] != "orchestrator":
        return "fmus.build" if module == "fmus.build" else parts[0]
    if len(parts) > 1 and parts[1] in ("pytest_plugin", "testing"):
        return "testing"
    if len(parts) > 1 and parts[1] in ("analyses", "studies", "cli"):
        return parts[1]
    return "engine"


def import_graph(root=ROOT):
    """``{module: {first-party module it imports}}`` for every module of the project's packages."""
    graph = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            imported = set()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    imported |= {alias.name for alias in node.names}
                elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    imported.add(node.module)
            graph[module] = {m for m in imported if m.split(".")[0] in PACKAGES and m != module}
    return graph


def violations(graph, allowed=ALLOWED):
    """``[(module, imported module)]`` where a layer imports one the diagram does not let it, and
    every import of a leaf (the command line, the pytest plugin) from outside it."""
    found = []
    for module, imports in graph.items():
        for target in sorted(imports):
            leaf = layer(target) in LEAVES and layer(target) != layer(module)
            if leaf or layer(target) == "cli" or layer(target) not in allowed[layer(module)]:
                found.append((module, target))
    return found


def cycles(graph):
    """Every import cycle between modules, each as the list of modules around it (a package counts as
    its ``__init__`` module)."""
    found, state = [], {}

    def visit(module, path):
        state[module] = "open"
        for target in sorted(graph.get(module, ())):
            if state.get(target) == "open":
                found.append(path[path.index(target):] + [target])
            elif target not in state:
                visit(target, path + [target])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    return found


def imported(graph, module):
    """Every first-party module that importing ``module`` imports, directly or through others (a
    module's packages included: Python imports them first)."""
    seen, todo = set(), [module]
    while todo:
        current = todo.pop()
        parts = current.split(".")
        for target in graph.get(current, set()) | {".".join(parts[:k]) for k in range(1, len(parts))}:
            if target not in seen and target != module:
                seen.add(target)
                todo.append(target)
    return seen


PACKAGER = {"orchestrator.build", "fmus.build"}
# running, sweeping and exporting a system (`cdpr-cosim run`, `sweep`, `export`) need no packager
RUNNING = ("orchestrator.run", "orchestrator.sweep", "orchestrator.export", "orchestrator.catalogue",
           "orchestrator.parallel", "orchestrator.stepping")


def test_every_import_follows_the_diagram():
    assert violations(import_graph()) == []


def test_no_import_cycle():
    assert cycles(import_graph()) == []


def test_every_module_has_a_layer_in_the_diagram():
    assert {layer(m) for m in import_graph()} <= set(ALLOWED)


@pytest.mark.parametrize("graph, broken", [
    # the cycle before the split: the CLI imported the sweep and the report, which imported back from it
    ({"orchestrator.cli": {"orchestrator.sweep", "orchestrator.report"},
      "orchestrator.sweep": {"orchestrator.cli"}, "orchestrator.report": {"orchestrator.cli"}},
     [("orchestrator.report", "orchestrator.cli"), ("orchestrator.sweep", "orchestrator.cli")]),
    # the engine reading a paper's numbers, and the physics importing the FMU layer
    ({"orchestrator.results": {"orchestrator.studies.published"}, "cdpr.robot": {"fmus.base"}},
     [("orchestrator.results", "orchestrator.studies.published"), ("cdpr.robot", "fmus.base")]),
    # the engine or the command line reaching into the pytest plugin, which is a leaf
    ({"orchestrator.sweep": {"orchestrator.testing.runs"}, "orchestrator.cli": {"orchestrator.pytest_plugin"},
      "orchestrator.pytest_plugin": {"orchestrator.testing.runs"}},
     [("orchestrator.sweep", "orchestrator.testing.runs"), ("orchestrator.cli", "orchestrator.pytest_plugin")]),
])
def test_the_checks_catch_what_the_tree_once_had(graph, broken):
    assert sorted(violations(graph)) == sorted(broken)


@pytest.mark.parametrize("module", RUNNING)
def test_running_and_sweeping_import_nothing_of_the_packager(module):
    graph = import_graph()
    assert module in graph and imported(graph, module) & PACKAGER == set()


def test_the_packager_check_sees_an_import_through_other_modules():
    # the tree before the catalogue: run resolved a name through the build, which imports fmus.build
    old = {"orchestrator.run": {"orchestrator.build", "orchestrator.stepping"},
           "orchestrator.build": {"fmus.build", "orchestrator.docs"}, "orchestrator.sweep": {"orchestrator.binding"},
           "orchestrator.binding": {"orchestrator.loading"}, "fmus.build": {"cdpr.robot"}}
    assert imported(old, "orchestrator.run") & PACKAGER == PACKAGER
    assert imported(old, "orchestrator.sweep") == {"orchestrator", "orchestrator.binding", "orchestrator.loading"}


def test_the_cycle_check_finds_the_old_cycle():
    old = {"orchestrator.cli": {"orchestrator.sweep"}, "orchestrator.sweep": {"orchestrator.cli"},
           "orchestrator.build": set()}
    assert cycles(old) == [["orchestrator.cli", "orchestrator.sweep", "orchestrator.cli"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
