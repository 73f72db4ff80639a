"""The package's shape (issue 23): one import direction, no private name across
modules, small modules, a thin command line.

Every import is read from the source (ast), module-level and function-level
alike, so a cycle hidden in a function body is still a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "yoshifab"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _package(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]


def _resolve(importer: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = _package(importer).split(".")
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(name: str) -> list[tuple[str, list[str]]]:
    """(imported yoshifab module, names taken from it) for every import in a module."""
    tree = ast.parse(MODULES[name].read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.startswith("yoshifab")]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(name, node)
            if not target.startswith("yoshifab"):
                continue
            for a in node.names:  # `from . import x` imports the module x
                sub = f"{target}.{a.name}"
                out.append((sub, []) if sub in MODULES else (target, [a.name]))
    return out


def graph() -> dict[str, set[str]]:
    """Module -> the yoshifab modules it imports (a package's __init__ excluded
    as a target when the import names a submodule through it)."""
    return {m: {t for t, _ in imports(m) if t in MODULES and t != m} for m in MODULES}


def _cycle(g: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(g[m]):
            if state.get(t) == 1:
                return stack[stack.index(t):] + [t]
            if t not in state and (found := visit(t)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state and (found := visit(m)):
            return found
    return None


def _is_reexport(importer: str, target: str) -> bool:
    """A package's __init__ gathering its submodules' names is not a cycle
    through the package: importing `pkg.sub` runs `pkg/__init__` first anyway."""
    return MODULES[importer].name == "__init__.py" and target.startswith(importer + ".")


def test_no_import_cycle():
    g = graph()
    # An edge into a package's __init__ from inside that package is how Python
    # loads it; count the edges that are real dependencies between modules.
    g = {m: {t for t in ts if not (MODULES[t].name == "__init__.py" and m.startswith(t + "."))} for m, ts in g.items()}
    assert _cycle(g) is None, f"import cycle: {' -> '.join(_cycle(g))}"


#: Names with a leading underscore that their library documents as its public interface.
DOCUMENTED = {"os._exit"}  # (the os module's call that ends the process without the interpreter's teardown)


def test_no_private_name_crosses_a_module():
    crossing = []
    for m in MODULES:
        for target, names in imports(m):
            crossing += [f"{m}: from {target} import {n}" for n in names if n.startswith("_") and n != "__version__"]
        tree = ast.parse(MODULES[m].read_text())
        aliases = {a.asname or a.name for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))
                   for a in node.names}
        crossing += [f"{m}: {node.value.id}.{node.attr}" for node in ast.walk(tree)
                     if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                     and node.value.id in aliases and node.attr.startswith("_") and not node.attr.startswith("__")
                     and f"{node.value.id}.{node.attr}" not in DOCUMENTED]
    assert not crossing, "\n".join(crossing)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_is_small(name):
    lines = len(MODULES[name].read_text().splitlines())
    limit = 350 if name == "yoshifab.cli" else 600
    assert lines <= limit, f"{name} has {lines} lines (limit {limit})"


def test_top_level_is_short():
    top = [p.name for p in ROOT.glob("*.py")]
    assert len(top) <= 15, sorted(top)


def test_every_package_is_installed():
    """pyproject lists packages by name: one left out is missing from a wheel (``pip install .``)."""
    import tomllib

    data = tomllib.loads((ROOT.parent / "pyproject.toml").read_text())
    listed = set(data["tool"]["setuptools"]["packages"])
    on_disk = {m for m, path in MODULES.items() if path.name == "__init__.py"}
    assert on_disk - listed == set(), f"add to [tool.setuptools] packages: {sorted(on_disk - listed)}"
