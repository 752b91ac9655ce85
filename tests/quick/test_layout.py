"""The layout's rules, read from the source: who imports whom (DESIGN.md 2 and generator/dataset's
docstring), no import circles (function-level imports included), one home per contract fact."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("handmodel", "generator", "blender_scenes", "training", "tracker", "synthhands")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _sources() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes inside `if TYPE_CHECKING:` blocks (never run)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return skip


def imports_of(path: Path, modules: dict[str, Path]) -> set[str]:
    """First-party modules `path` imports anywhere (module level or inside functions)."""
    tree = ast.parse(path.read_text())
    skip = _type_checking_nodes(tree)
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # `from pkg import name` imports pkg.name when it is a module, else pkg itself
            names = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                     for a in node.names]  # fmt: skip
        out |= {n for n in names if n.split(".")[0] in PACKAGES and n in modules}
    return out


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    modules = _sources()
    return {name: imports_of(path, modules) - {name} for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles(graph):
    assert _cycles(graph) == []


def test_the_checker_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _importers(graph, prefix):
    return {m for m, deps in graph.items() for d in deps if d == prefix or d.startswith(prefix + ".")}


def test_who_imports_whom(graph):
    def inside(m, pkg):
        return m == pkg or m.startswith(pkg + ".")

    for module, deps in graph.items():
        if inside(module, "generator.dataset"):  # the data contract is the ground floor
            bad = {d for d in deps if not (inside(d, "generator.dataset") or inside(d, "handmodel"))}
            assert not bad, (module, bad)
        if inside(module, "handmodel"):
            assert all(inside(d, "handmodel") for d in deps), module
        if inside(module, "generator"):
            assert not any(inside(d, p) for d in deps for p in ("training", "tracker", "blender_scenes"))
    # nothing imports blender_scenes: the generator starts it as a subprocess
    assert all(m.startswith("blender_scenes") for m in _importers(graph, "blender_scenes"))


def _code_strings(path: Path):
    """String constants of a module that are not docstrings."""
    tree = ast.parse(path.read_text())
    docs = {
        id(n.body[0].value)
        for n in ast.walk(tree)
        if isinstance(n, ast.Module | ast.ClassDef | ast.FunctionDef) and n.body
        and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)
    }  # fmt: skip
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            yield node.value


def test_one_home_for_the_calibration_and_the_blender_launch():
    sources = list(_sources().values()) + sorted((ROOT / "benchmarks").glob("*.py"))
    calibration = {p.relative_to(ROOT).as_posix() for p in sources if "475.62" in p.read_text()}
    assert calibration == {"generator/dataset/calibration.py"}
    outside = [p for p in sources if not p.is_relative_to(ROOT / "blender_scenes")]
    launchers = {
        p.relative_to(ROOT).as_posix()
        for p in outside
        if any("blender_scenes" in s for s in _code_strings(p))
    }
    assert launchers == {"generator/render/launcher.py"}
