"""The package graph is acyclic and points one way: bring-up -> nodes -> contract -> core.

Read from the source (every import statement, also those inside functions), not from what a
running interpreter happens to have loaded.
"""

import ast
import re
import sys
from pathlib import Path

import pytest
import tomllib

REPO = Path(__file__).resolve().parents[1]
CORE = REPO / "src" / "uav_mpc"
NODE_PACKAGES = ("sim_pkg", "enemy_pkg", "planner_pkg")
#: Import names of distributions whose import name differs from the distribution name.
IMPORT_NAMES = {"pyyaml": "yaml"}
#: What the core may import besides the standard library and itself: its pyproject dependencies.
CORE_DEPENDENCIES = {IMPORT_NAMES.get(name, name) for name in (
    re.split(r"[^A-Za-z0-9_.-]", d)[0].lower()
    for d in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"])}


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, root: Path) -> set[str]:
    """Absolute names of the modules a file imports (relative imports resolved)."""
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    return found


def graph(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports."""
    files = {module_name(p, root): p for p in (root / package).rglob("*.py")}
    return {m: {i for i in imports(p, root) if i in files and i != m} for m, p in files.items()}


def top_level(root: Path, package: str) -> set[str]:
    return {i.split(".")[0] for p in (root / package).rglob("*.py") for i in imports(p, root)}


def test_the_core_imports_nothing_but_the_standard_library_and_its_declared_dependencies():
    foreign = top_level(REPO / "src", "uav_mpc") - set(sys.stdlib_module_names) - CORE_DEPENDENCIES
    assert foreign == {"uav_mpc"}


@pytest.mark.parametrize("package", NODE_PACKAGES)
def test_a_node_package_depends_on_the_contract_and_the_core_not_on_another_node_or_the_bringup(
    package,
):
    ours = top_level(REPO / package, package)
    assert "uav_mpc_ros" in ours and "uav_mpc" in ours
    assert not ours & ({*NODE_PACKAGES, "uav_mpc_bringup"} - {package})


def test_the_core_names_no_module_of_a_ros_package_even_in_a_string():
    ros = ("uav_mpc_ros", "uav_mpc_bringup", *NODE_PACKAGES)
    named = {(p.name, node.value) for p in CORE.rglob("*.py")
             for node in ast.walk(ast.parse(p.read_text()))
             if isinstance(node, ast.Constant) and isinstance(node.value, str)
             and re.match(rf"^({'|'.join(ros)})\.\w", node.value)}
    assert not named  # a module run by name (python -m ...) belongs to the ROS side


def test_the_contract_depends_on_the_core_only():
    ours = top_level(REPO / "uav_mpc_ros", "uav_mpc_ros")
    assert not ours & {*NODE_PACKAGES, "uav_mpc_bringup"}


#: Every package of the repository: (where its source is, its import name).
PACKAGES = [(REPO / "src", "uav_mpc"), (REPO / "uav_mpc_ros", "uav_mpc_ros"),
            *((REPO / p, p) for p in NODE_PACKAGES), (REPO / "uav_mpc_bringup", "uav_mpc_bringup")]


@pytest.mark.parametrize("root, package", PACKAGES, ids=[p for _, p in PACKAGES])
def test_no_two_modules_import_each_other_directly_or_through_others(root, package):
    edges = graph(root, package)
    done: set[str] = set()

    def visit(m: str, path: tuple[str, ...]) -> None:
        if m in path:
            pytest.fail("import cycle: " + " -> ".join(path[path.index(m):] + (m,)))
        if m in done:
            return
        for n in sorted(edges[m]):
            visit(n, path + (m,))
        done.add(m)

    for m in sorted(edges):
        visit(m, ())
