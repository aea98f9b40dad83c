"""The house's rules, read from the source: no import circle, none running back up, one
concern per module stated in its first docstring line, no changelog in the code."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import buoyland

SRC = Path(buoyland.__file__).parent

#: the floors of the house, lowest first: a package may import only its own floor or lower
#: ones (docs/architecture.md); cli and the package's face stand above everything
FLOORS = [
    {"core"},
    {"config", "io", "vision", "report", "inertia"},
    {"plant"},
    {"sensors", "control"},
    {"estimation", "analysis"},
    {"mission", "field"},
    {"sim"},
    {"campaign"},
    {"cli", "__init__", "__main__"},
]


def _modules() -> dict[str, Path]:
    out = {}
    for p in SRC.rglob("*.py"):
        parts = list(p.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The buoyland modules ``name`` imports anywhere in its text (in functions too)."""
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = pkg
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            mod = (base + "." + node.module if node.module else base) if node.level else node.module
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                found.add(sub if sub in known else mod)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m in known and m != name}


def _floor(module: str) -> int:
    top = module.split(".")[1] if "." in module else "__init__"
    for i, floor in enumerate(FLOORS):
        if top in floor:
            return i
    raise AssertionError(f"{module}: its package is on no floor of the house")


def test_no_import_circle_and_none_running_back_up():
    mods = _modules()
    graph = {m: _imports(m, p, set(mods)) for m, p in mods.items()}
    up = [(m, d) for m, deps in graph.items() for d in deps
          if _floor(d) > _floor(m) and not d == "buoyland"]  # fmt: skip
    assert not up, f"imports running back up: {up}"
    # a circle among modules: depth-first search for a back edge (package faces excluded,
    # since importing a subpackage runs its __init__ by construction)
    faces = {m for m, p in mods.items() if p.name == "__init__.py"}
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph[m] - faces):
            if state.get(d) == 1:
                raise AssertionError("import circle: " + " -> ".join(trail[trail.index(d):] + [d]))
            if d not in state:
                visit(d, [*trail, d])
        state[m] = 2

    for m in sorted(set(mods) - faces):
        if m not in state:
            visit(m, [m])


def test_every_module_states_its_concern_in_one_line():
    for name, path in _modules().items():
        doc = ast.get_docstring(ast.parse(path.read_text()))
        assert doc, f"{name}: no module docstring"
        first = doc.split("\n")[0]
        assert first.rstrip().endswith("."), f"{name}: first docstring line is not a sentence"
        assert len(first) <= 100, f"{name}: first docstring line over 100 characters"


def test_no_changelog_in_the_code():
    """History belongs in commits and docs/lab/, not in the source: no issue numbers, no
    dates."""
    pattern = re.compile(r"\bissue \d+|\b20\d\d-\d\d-\d\d\b", re.IGNORECASE)
    for path in _modules().values():
        for i, line in enumerate(path.read_text().splitlines(), 1):
            assert not pattern.search(line), f"{path}:{i}: {line.strip()}"
