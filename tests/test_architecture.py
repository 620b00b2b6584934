"""The package's layers: no import cycles, no import that runs upward (docs/architecture.md).

Every ``import`` in ``src/glovla`` counts, lazy ones inside functions included: a lazy import
hides a dependency from the import-time order, not from the design. ``from pkg import submodule``
is an edge to the submodule only (the package's ``__init__`` runs either way, as a parent).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: The layers, bottom first; a module may import from its own layer and the ones below.
#: A module belongs to the longest prefix that names it.
LAYERS: tuple[tuple[str, ...], ...] = (
    # 0 foundation: constants, geometry, atomic files, optional dependencies, worker pools
    ("glovla", "glovla.constants", "glovla.errors", "glovla.extras", "glovla.io", "glovla.geometry", "glovla.gripper",
     "glovla.parallel"),
    # 1 the policy interface and its wire format
    ("glovla.policies", "glovla.policies.base", "glovla.policies.wrappers", "glovla.policies.msgpack_numpy"),
    # 2 the method: transport controller, switching policy, FullVLA runner, extraction rules, target identification
    ("glovla.control", "glovla.extraction", "glovla.extraction.rules", "glovla.grounding"),
    # 3 the simulator (knows clean LIBERO tasks and the scene-builder protocol only)
    ("glovla.sim",),
    # 4 scene suites, and the map from scene ids to builders
    ("glovla.challenge", "glovla.liberoplus", "glovla.scenes", "glovla.localization", "glovla.randomization"),
    # 5 agents and data: the demo/clip file schema (and other projects' formats), the expert, clips, learned
    # policies, remote clients
    ("glovla.datafile", "glovla.expert", "glovla.extraction.dataset", "glovla.policies.vla",
     "glovla.policies.clients", "glovla.policies.oracle", "glovla.localization.frames", "glovla.localization.train",
     "glovla.formats"),
    # 6 making policies from specs, serving them
    ("glovla.policies.factory", "glovla.policies.server"),
    # 7 evaluation: one episode, the protocol, corruptions, videos
    ("glovla.evaluation",),
    # 8 reports, tools and entry points
    ("glovla.evaluation.tables", "glovla.evaluation.plots", "glovla.evaluation.html", "glovla.evaluation.report",
     "glovla.tools", "glovla.studies", "glovla.envs", "glovla.mainjob", "glovla.cli"),
)


def layer_of(module: str) -> int:
    best, layer = -1, None
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, layer = len(p), i
    if layer is None:
        raise AssertionError(f"module {module} is in no layer; add it to LAYERS")
    return layer


def _modules() -> dict[str, Path]:
    out = {}
    for p in (SRC / "glovla").rglob("*.py"):
        parts = p.relative_to(SRC).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def import_graph() -> dict[str, set[str]]:
    """``{module: modules of glovla it imports}`` from the source files' syntax trees."""
    mods = _modules()
    graph: dict[str, set[str]] = {}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = mod if is_pkg else mod.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names if a.name.split(".")[0] == "glovla"}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.split(".")[0] != "glovla":
                    continue
                subs = {f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods}
                deps |= subs
                if len(subs) < len(node.names):  # some names come from the module itself
                    deps.add(target)
        graph[mod] = {d for d in deps if d != mod and d in mods}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as ``[a, b, ..., a]``, or ``None``."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                found = visit(d)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    return sorted(f"{m} (layer {layer_of(m)}) -> {d} (layer {layer_of(d)})"
                  for m, deps in graph.items() for d in deps if layer_of(d) > layer_of(m))


def test_the_package_has_no_import_cycle():
    assert find_cycle(import_graph()) is None, " -> ".join(find_cycle(import_graph()))


def test_no_module_imports_a_layer_above_its_own():
    assert upward_imports(import_graph()) == []


def test_every_module_is_in_a_layer():
    for m in import_graph():
        layer_of(m)


def test_the_simulator_never_imports_a_scene_suite():
    graph = import_graph()
    sim = {m for m in graph if m == "glovla.sim" or m.startswith("glovla.sim.")}
    assert sim and all(not d.startswith(("glovla.challenge", "glovla.scenes")) for m in sim for d in graph[m])


# ---------------------------------------------------------------------------- the checker itself
def test_find_cycle_finds_a_cycle_and_only_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_upward_imports_are_reported_with_their_layers():
    bad = upward_imports({"glovla.sim.env": {"glovla.challenge.scene"}, "glovla.challenge.scene": {"glovla.sim.env"}})
    assert bad == ["glovla.sim.env (layer 3) -> glovla.challenge.scene (layer 4)"]


def test_layer_of_takes_the_longest_prefix():
    assert layer_of("glovla.extraction.rules") == 2
    assert layer_of("glovla.extraction.dataset") == 5
    assert layer_of("glovla.evaluation.protocol") == 7
    assert layer_of("glovla.evaluation.report") == 8
    with pytest.raises(AssertionError, match="no layer"):
        layer_of("numpy")
