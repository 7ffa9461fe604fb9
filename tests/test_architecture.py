"""The layering of src/hlip (docs/architecture.md): no import cycles, module sizes, no private
cross-module imports, and the one-encoding rules of the config tree and domains.

The layer order itself is the import-linter contract in pyproject.toml (``lint-imports`` in
``make test``); these tests add what a layers contract cannot see.
"""

from __future__ import annotations

import ast
from pathlib import Path

import grimp
import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "hlip"
MAX_LINES = 600


def _cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            child = next(it, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.find_modules_directly_imported_by(child)))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    m = stack.pop()
                    on_stack.discard(m)
                    comp.append(m)
                    if m == node:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_no_import_cycle_among_hlip_modules() -> None:
    """Every import inside hlip (module level and lazy, function level) points one way."""
    graph = grimp.build_graph("hlip", cache_dir=None)
    # a package's __init__ importing its own submodules is not a cycle of concepts
    for pkg in [m for m in graph.modules if (SRC.parent / m.replace(".", "/") / "__init__.py").is_file()]:
        for child in graph.find_children(pkg):
            if graph.direct_import_exists(importer=pkg, imported=child):
                graph.remove_import(importer=pkg, imported=child)
    assert _cycles(graph) == []


def test_a_cycle_is_detected() -> None:
    """The cycle finder itself finds a planted cycle (so the test above can fail)."""
    graph = grimp.build_graph("hlip", cache_dir=None)
    graph.add_import(importer="hlip.errors", imported="hlip.apps.cassie_cli")
    assert any("hlip.errors" in c and "hlip.apps.cassie_cli" in c for c in _cycles(graph))


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_module_size_and_private_imports(path: Path) -> None:
    """At most 600 lines unless the docstring states why (a ``Size:`` paragraph); no module imports
    another's private (underscore) names."""
    text = path.read_text()
    tree = ast.parse(text)
    if len(text.splitlines()) > MAX_LINES:
        assert "Size:" in (ast.get_docstring(tree) or ""), f"{path}: > {MAX_LINES} lines without a reason"
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("hlip"):
            private = [a.name for a in node.names if a.name.startswith("_") and a.name != "__version__"]
            assert not private, f"{path}: imports private {private} from {node.module}"


def test_config_tree_keys_are_documented_and_typed() -> None:
    """Every leaf of the walk config tree has a dotted key; the layers own their nodes."""
    from hlip.config import keys
    from hlip.sim.walk_config import WalkConfig

    k = keys(WalkConfig)
    for key in (
        "velocity",
        "planner.gait.t_ssp_s",
        "planner.velocity_estimate",
        "wbc.weights.torque",
        "wbc.eps_swing_s",
        "wbc.domain.touchdown_detect_height_m",
        "wbc.solver.name",
        "robot.model",
        "estimator.name",
    ):
        assert key in k
    # distinct names for distinct things: the swing foot's target height vs the detection threshold
    assert "planner.gait.swing_touchdown_height_m" in k and not any(
        x.endswith(".touchdown_height_m") for x in k
    )
