"""The import direction of the README's architecture diagram, read from the code: which layer may import
which, which of cdpr's packages may import which (a model's package knows no other model, the tension
distribution no model, the kernel loader nothing of cdpr), where the kernels-or-plain choice is made, and
no cycle between modules (imports inside functions count: that is where cycles hid)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PACKAGES = ("cdpr", "fmus", "ssp", "orchestrator")
# the FMI plumbing: what a component hands it, it does not import (fmus/base.py's docstring)
PLUMBING = {"fmus.base", "fmus.declarations", "fmus.accessors", "fmus.fmu_state", "fmus.model_description",
            "fmus.errors"}

# layer -> the layers it may import (itself included where its modules import each other)
ALLOWED = {
    "cdpr.native": {"cdpr.native"},   # the C compiler driver and the kernels' loader, below every package
    "cdpr": {"cdpr", "cdpr.native"},
    "fmus.plumbing": {"fmus.plumbing"},
    "fmus": {"fmus", "fmus.plumbing", "cdpr", "cdpr.native"},
    # the packagers, pythonfmu's and the native one (fmus/native reads the declaration through the first):
    # the part of fmus/ the engine may import
    "fmus.build": {"fmus", "fmus.build", "cdpr", "cdpr.native"},
    "ssp": set(),
    # the engine's compiled stepping loop (orchestrator/master.py) is compiled by cdpr.native's driver
    "engine": {"engine", "ssp", "fmus.build", "cdpr.native"},
    "analyses": {"analyses", "engine", "cdpr", "cdpr.native"},
    "studies": {"studies", "analyses", "engine", "cdpr", "cdpr.native", "fmus", "fmus.plumbing", "fmus.build", "ssp"},
    "cli": {"engine", "analyses", "studies", "cdpr", "cdpr.native"},
    "testing": {"testing", "engine", "ssp", "fmus.build", "cdpr", "cdpr.native"},   # the pytest plugin and its package
}
LEAVES = ("cli", "testing")   # layers nothing outside them imports


def layer(module):
    """The layer of a dotted module name: the engine is ``orchestrator`` less its sub-packages, and
    ``cdpr.native``, ``fmus.build`` with ``fmus.native`` (the packagers) and the FMI plumbing (:data:`PLUMBING`)
    layers of their own, and so are the pytest plugin and the package it gives tests."""
    parts = module.split(".")
    if parts[0] != "orchestrator":
        if parts[:2] == ["cdpr", "native"]:
            return "cdpr.native"
        if module == "fmus.build" or parts[:2] == ["fmus", "native"]:
            return "fmus.build"
        return "fmus.plumbing" if module in PLUMBING else parts[0]
    if len(parts) > 1 and parts[1] in ("pytest_plugin", "testing"):
        return "testing"
    if len(parts) > 1 and parts[1] in ("analyses", "studies", "cli"):
        return parts[1]
    return "engine"


# cdpr's packages -> the cdpr packages each may not import, or (ONLY) the only ones it may
SEPARATE = {
    "cdpr.point_mass": ("cdpr.rigid_body",),            # a model's package knows no other model
    "cdpr.rigid_body": ("cdpr.point_mass",),
    # structure matrices and bounds in, tensions out: no robot, no model
    "cdpr.tension_distribution": ("cdpr.point_mass", "cdpr.rigid_body", "cdpr.trajectory_generation", "cdpr.robot"),
}
ONLY = {"cdpr.native": ("cdpr.native",)}                 # the kernels' loader, below every package


def _modules(root):
    """``{dotted module name: path}`` of every module of the project's packages."""
    found = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def import_graph(root=ROOT):
    """``{module: {first-party module it imports}}`` for every module of the project's packages; ``from
    package import module`` counts as importing that module."""
    modules = _modules(root)
    graph = {}
    for module, path in modules.items():
        imported = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                imported |= {f"{node.module}.{alias.name}" if f"{node.module}.{alias.name}" in modules else node.module
                             for alias in node.names}
        graph[module] = {m for m in imported if m.split(".")[0] in PACKAGES and m != module}
    return graph


def _within(module, package):
    return module == package or module.startswith(package + ".")


def cdpr_violations(graph, separate=SEPARATE, only=ONLY):
    """``[(module, imported module)]`` where one of cdpr's packages imports one it may not."""
    found = []
    for module, imports in graph.items():
        for target in sorted(imports):
            refused = any(_within(module, p) and any(_within(target, q) for q in others)
                          for p, others in separate.items())
            refused |= any(_within(module, p) and _within(target, "cdpr")
                           and not any(_within(target, q) for q in allowed) for p, allowed in only.items())
            if refused:
                found.append((module, target))
    return found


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
                found.append([*path[path.index(target):], target])
            elif target not in state:
                visit(target, [*path, target])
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


def test_cdpr_packages_import_only_what_they_may():
    graph = import_graph()
    assert cdpr_violations(graph) == []
    assert {p for p in (*SEPARATE, *ONLY) if not any(_within(m, p) for m in graph)} == set()   # none misspelt


def test_the_kernels_or_the_plain_code_is_chosen_in_cdpr_packages_only():
    """Only the package of a C twin imports its binding (``cdpr.<package>.kernels``), in its ``__init__``,
    which exports the function that runs: a component imports that one name."""
    importers = {(module, target) for module, imports in import_graph().items()
                 for target in imports if target.startswith("cdpr.") and target.endswith(".kernels")}
    assert importers == {("cdpr.point_mass", "cdpr.point_mass.kernels"), ("cdpr.rigid_body", "cdpr.rigid_body.kernels"),
                         ("cdpr.trajectory_generation", "cdpr.trajectory_generation.kernels")}


def test_every_error_of_cdpr_derives_from_cdpr_error():
    """Each package's errors live in its errors module, every one a CDPRError."""
    import importlib
    import inspect

    from cdpr.errors import CDPRError

    errors = [(module, cls) for module, path in _modules(ROOT).items() if _within(module, "cdpr")
              for node in ast.parse(path.read_text(encoding="utf-8")).body
              if isinstance(node, ast.ClassDef) and node.name.endswith("Error")
              for cls in [getattr(importlib.import_module(module), node.name)]]
    assert {module for module, _ in errors} == {"cdpr.errors", "cdpr.point_mass.errors", "cdpr.rigid_body.errors",
                                                 "cdpr.trajectory_generation.errors"}
    assert [cls for _, cls in errors if not (inspect.isclass(cls) and issubclass(cls, CDPRError))] == []


MODEL_NAMES = {"point_mass", "rigid_body"}   # robot.model in a robot file: the loader reads it, nothing else


def kind_tests(source):
    """Line numbers where ``source`` tests a robot's kind by its name: ``x["model"]``, ``x.model`` compared,
    or a model's name compared."""
    lines = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant) and node.slice.value == "model":
            lines.add(node.lineno)
        elif isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(isinstance(s, ast.Attribute) and s.attr == "model" for s in sides) or any(
                    isinstance(s, ast.Constant) and s.value in MODEL_NAMES for s in sides):
                lines.add(node.lineno)
    return sorted(lines)


def test_code_chooses_a_robots_kind_by_its_type_never_by_its_name():
    found = {module: lines for module, path in _modules(ROOT).items() if module != "cdpr.robot"
             for lines in [kind_tests(path.read_text(encoding="utf-8"))] if lines}
    assert found == {}


def test_the_kind_check_sees_what_the_tree_once_had():
    assert kind_tests('if robot["model"] == "rigid_body":\n    pass\n') == [1]
    assert kind_tests('ok = robot.model != "point_mass"\n') == [1]
    assert kind_tests('ok = "rigid_body" in (kind,)\n') == [1]
    assert kind_tests("ok = isinstance(robot, RigidBodyRobot)\n") == []


@pytest.mark.parametrize("graph, broken", [
    # the cycle before the split: the CLI imported the sweep and the report, which imported back from it
    ({"orchestrator.cli": {"orchestrator.sweep", "orchestrator.report"},
      "orchestrator.sweep": {"orchestrator.cli"}, "orchestrator.report": {"orchestrator.cli"}},
     [("orchestrator.report", "orchestrator.cli"), ("orchestrator.sweep", "orchestrator.cli")]),
    # the engine reading a paper's numbers, and the physics importing the FMU layer
    ({"orchestrator.results": {"orchestrator.studies.published"}, "cdpr.robot": {"fmus.base"}},
     [("orchestrator.results", "orchestrator.studies.published"), ("cdpr.robot", "fmus.base")]),
    # the FMI plumbing loading the robot file and reading the version itself, and reaching up to a component
    ({"fmus.base": {"cdpr", "cdpr.robot", "fmus.robot_component"}, "fmus.robot_component": {"fmus.base", "cdpr"}},
     [("fmus.base", "cdpr"), ("fmus.base", "cdpr.robot"), ("fmus.base", "fmus.robot_component")]),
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


@pytest.mark.parametrize("graph, broken", [
    # the rigid body's statics on the point mass's DomainError, the split plant on the point mass
    ({"cdpr.rigid_body.statics": {"cdpr.point_mass.errors", "cdpr.rigid_body.geometry"}},
     [("cdpr.rigid_body.statics", "cdpr.point_mass.errors")]),
    # the tension distribution reading a model, the loader a binding
    ({"cdpr.tension_distribution.solvers": {"cdpr.rigid_body.geometry"},
      "cdpr.native": {"cdpr.point_mass.kernels", "cdpr.native.packing"}},
     [("cdpr.tension_distribution.solvers", "cdpr.rigid_body.geometry"), ("cdpr.native", "cdpr.point_mass.kernels")]),
])
def test_the_cdpr_checks_catch_what_the_tree_once_had(graph, broken):
    assert sorted(cdpr_violations(graph)) == sorted(broken)


def test_the_cycle_check_finds_the_old_cycle():
    old = {"orchestrator.cli": {"orchestrator.sweep"}, "orchestrator.sweep": {"orchestrator.cli"},
           "orchestrator.build": set()}
    assert cycles(old) == [["orchestrator.cli", "orchestrator.sweep", "orchestrator.cli"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
