"""The package's stages import one way only, and no module imports itself round a cycle.

Every module under src/turnout is parsed (not imported) with ``ast``; every import it makes,
at module level or inside a function, ``import turnout.x``, ``from turnout.x import y``,
relative ones and ``importlib.import_module("turnout.x")``, is mapped to the stage of the
imported module. A module may import the base modules, its own stage and earlier stages; the
stages of one tier (vehicle, contact) are independent of each other. ``turnout/__init__.py``
is the façade on top and may import anything; nothing below may import it.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

BASE = ("errors", "validation", "atomic", "cache", "progress", "jit_cache", "_version")
"""Top-level modules every stage may use; they import only each other."""

TIERS: tuple[tuple[str, ...], ...] = (
    ("design",),
    ("fe",),
    ("model",),
    ("analysis",),
    ("track",),
    ("vehicle", "contact"),
    ("simulation",),
    ("results",),
    ("plots",),
    ("report",),
    ("api",),
    ("cli",),
)
"""The stages in data-flow order; a tuple holds stages that must not import each other."""

CLI = ("cli", "cli_simulation", "cli_support", "cli_cache")
"""Top-level modules of the ``cli`` stage."""

FACADE = "turnout"
RANK = {stage: i for i, tier in enumerate(TIERS) for stage in tier}


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    target: str  # the imported module (the longest existing module of the name)
    line: int


def modules(src: Path) -> dict[str, Path]:
    """Dotted module name → file, for every module and package under ``src/turnout``."""
    out = {}
    for path in sorted((src / "turnout").rglob("*.py")):
        parts = path.relative_to(src).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(name: str, known: Mapping[str, Path]) -> str | None:
    """The longest existing module that ``name`` (a module, or a module's attribute) names."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        candidate = ".".join(parts[:n])
        if candidate in known:
            return candidate
    return None


def _imported_names(node: ast.AST, module: str, is_package: bool) -> Iterator[str]:
    """Dotted names an import node (or an import_module call with a literal) may load."""
    if isinstance(node, ast.Import):
        yield from (alias.name for alias in node.names)
    elif isinstance(node, ast.ImportFrom):
        if node.level:
            package = module.split(".") if is_package else module.split(".")[:-1]
            base = package[: len(package) - (node.level - 1)]
            origin = ".".join([*base, *([node.module] if node.module else [])])
        else:
            origin = node.module or ""
        # ``from a import b`` loads a.b if b is a module, else only a: yield both, longest wins
        yield from (f"{origin}.{alias.name}" for alias in node.names)
    elif (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute | ast.Name)
        and (node.func.attr if isinstance(node.func, ast.Attribute) else node.func.id)
        == "import_module"
        and node.args
        and isinstance(node.args[0], ast.Constant)
        and isinstance(node.args[0].value, str)
    ):
        yield node.args[0].value


def imports(src: Path) -> list[Import]:
    """Every import of a turnout module by a turnout module, at any depth of the code."""
    known = modules(src)
    found = []
    for module, path in known.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        for node in ast.walk(tree):
            for name in _imported_names(node, module, is_package):
                if name.split(".")[0] != FACADE:
                    continue
                target = _resolve(name, known)
                if target is not None and target != module:
                    found.append(Import(module, target, getattr(node, "lineno", 0)))
    return list(dict.fromkeys(found))  # one per line: ``from a import b, c`` names a twice


def stage_of(module: str) -> str | None:
    """``base``, a stage of :data:`TIERS`, the façade, or None for a module nobody placed."""
    if module == FACADE:
        return FACADE
    top = module.split(".")[1]
    if top in BASE:
        return "base"
    if top in CLI:
        return "cli"
    return top if top in RANK else None


def stage_violations(found: list[Import], known: Mapping[str, Path]) -> list[str]:
    problems = []
    for module in known:
        if stage_of(module) is None:
            problems.append(f"{module} belongs to no stage: add it to TIERS, BASE or CLI")
    for imp in found:
        a, b = stage_of(imp.module), stage_of(imp.target)
        if a is None or b is None or a == FACADE or a == b:
            continue
        where = f"{imp.module} (line {imp.line}, stage {a}) imports {imp.target} (stage {b})"
        if b == FACADE:
            problems.append(f"{where}: only the façade's users may import it")
        elif a == "base" and b != "base":
            problems.append(f"{where}: base modules import only base modules")
        elif b != "base" and RANK[b] > RANK[a]:
            problems.append(f"{where}: a later stage")
        elif b != "base" and RANK[b] == RANK[a]:
            problems.append(f"{where}: stages of one tier are independent")
    return problems


def cycles(found: list[Import]) -> list[list[str]]:
    """One cycle per strongly connected group of modules (Tarjan), as a closed path."""
    graph: dict[str, set[str]] = {}
    for imp in found:
        graph.setdefault(imp.module, set()).add(imp.target)
        graph.setdefault(imp.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def visit(v: str) -> None:  # recursion depth ≤ the number of modules (~150)
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.add(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_closed_path(graph, group) for group in groups]


def _closed_path(graph: Mapping[str, set[str]], group: set[str]) -> list[str]:
    """A shortest path round the cycle through the group's first module (breadth first)."""
    start = min(group)
    parent: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph[v] & group):
                if w == start:  # closed: walk the parents back from v to the start
                    path = [v]
                    while path[-1] != start:
                        path.append(parent[path[-1]])
                    return [*reversed(path), start]
                if w not in parent:
                    parent[w] = v
                    following.append(w)
        frontier = following
    raise AssertionError(f"no cycle through {start}")  # pragma: no cover - Tarjan found one


def test_every_import_goes_to_the_same_or_an_earlier_stage() -> None:
    problems = stage_violations(imports(SRC), modules(SRC))
    assert not problems, "\n".join(problems)


def test_no_module_imports_itself_round_a_cycle() -> None:
    found = cycles(imports(SRC))
    assert not found, "\n".join("import cycle: " + " → ".join(c) for c in found)


# -- the checks themselves, on a made-up package --------------------------------------------------
BAD_TREE = {
    "__init__.py": "from turnout.cli import main\n",  # the façade may import anything
    "errors.py": "",
    "cache.py": "from turnout.errors import E\n",
    "atomic.py": "def f():\n    from turnout.fe.model import FEModel\n",
    "design/__init__.py": "",
    "design/params.py": "import turnout\n\ndef f():\n    from turnout.contact.profiles import P\n",
    "fe/__init__.py": "",
    "fe/model.py": "import turnout.model.bodies\nfrom turnout import cache\n",
    "model/__init__.py": "",
    "model/bodies.py": "from ..fe.model import FEModel\n",
    "contact/__init__.py": "",
    "contact/profiles.py": "from . import sibling\n",
    "contact/sibling.py": "from turnout.vehicle.model import X\n",
    "vehicle/__init__.py": "",
    "vehicle/model.py": "def f():\n    from turnout.vehicle import static\n",
    "vehicle/static.py": "from turnout.vehicle.model import VehicleModel\n",
    "results/__init__.py": "",
    "results/netcdf.py": "from turnout.errors import E\n",
    "cli.py": "from turnout.results import netcdf\n",
    "stray.py": "",
}


@pytest.fixture
def bad_tree(tmp_path: Path) -> Path:
    for name, text in BAD_TREE.items():
        path = tmp_path / "turnout" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp_path


def test_the_stage_check_names_every_kind_of_bad_import(bad_tree: Path) -> None:
    problems = stage_violations(imports(bad_tree), modules(bad_tree))
    expected = [
        "turnout.stray belongs to no stage",
        "turnout.atomic (line 2, stage base) imports turnout.fe.model (stage fe): base modules",
        "turnout.design.params (line 1, stage design) imports turnout (stage turnout): only",
        "turnout.design.params (line 4, stage design) imports turnout.contact.profiles "
        "(stage contact): a later stage",  # inside a function
        "turnout.fe.model (line 1, stage fe) imports turnout.model.bodies (stage model)",
        "turnout.contact.sibling (line 1, stage contact) imports turnout.vehicle.model "
        "(stage vehicle): stages of one tier are independent",
    ]
    for text in expected:
        assert sum(text in p for p in problems) == 1, (text, problems)
    assert len(problems) == len(expected), problems


def test_the_cycle_check_finds_a_cycle_through_a_function_level_import(bad_tree: Path) -> None:
    found = cycles(imports(bad_tree))
    assert sorted(found) == sorted(
        [
            ["turnout.vehicle.model", "turnout.vehicle.static", "turnout.vehicle.model"],
            ["turnout.fe.model", "turnout.model.bodies", "turnout.fe.model"],  # relative import
        ]
    ), found
