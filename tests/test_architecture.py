"""The layering: no module imports a higher layer or wing (docs/ARCHITECTURE.md)."""

import ast

import pytest
from conftest import REPO

ORDER = ("robots", "toolbox", "controllers", "rl.profiles", "rl.envs", "rl.learning", "rl.faces")


def layer(module: str) -> int:
    """Index in ORDER of the layer that holds `module` (the rl package itself: its bottom)."""
    for index in range(len(ORDER) - 1, -1, -1):
        if module == ORDER[index] or module.startswith(ORDER[index] + "."):
            return index
    return ORDER.index("rl.profiles") if module == "rl" else -1


def imports(path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


MODULES = sorted(
    p for top in ("robots", "toolbox", "controllers", "rl") for p in (REPO / top).rglob("*.py")
)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(REPO)))
def test_imports_point_down(path):
    name = ".".join(path.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
    own = layer(name)
    upward = sorted(m for m in imports(path) if layer(m) > own)
    if name == "rl":  # the package registers the environments on import
        upward = [m for m in upward if m != "rl.envs"]
    assert not upward, f"{name} imports the higher {upward}"


def test_the_check_sees_a_violation():
    assert layer("rl.faces.cli") > layer("rl.learning.trainer") > layer("rl.envs.walker")
    assert layer("controllers.parent") > layer("toolbox.compass") > layer("robots.compass")
