"""The import graph of the four packages: layers import only downward, and no module imports
itself back through others (no cycle), counting imports inside functions too.

Layers, bottom up: ``physical_description`` < ``linear_models`` < ``mbs_models`` < ``comparisons``.
(Which parts of ``linear_models`` the multibody side may use is checked in ``test_mbs_model.py``.)
Inside ``comparisons`` the rooms are ordered the same way, bottom up: ``results`` (schema,
JSON, defaults, limits) < ``testlab`` (signal processing) < ``report`` (renders, decides
nothing) < ``harness`` (numerics bridges, verdicts, the validate job) < ``campaign`` < ``cli``;
every module of ``comparisons`` lives in one of them (only the package ``__init__`` and
``__main__`` sit at its top). No module imports a name starting with ``_`` from another module.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("physical_description", "linear_models", "mbs_models", "comparisons")
ROOMS = ("results", "testlab", "report", "harness", "campaign", "cli")


def _modules(root: Path) -> dict[str, Path]:
    mods = {}
    for pkg in LAYERS:
        for p in (root / pkg).rglob("*.py"):
            parts = p.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            mods[name] = p
    return mods


def _targets(name: str, path: Path, node: ast.AST) -> list[str]:
    """Fully qualified names an import statement refers to (modules or names inside modules)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if not isinstance(node, ast.ImportFrom):
        return []
    if node.level:
        base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        base = base[: len(base) - node.level + 1]
        root = ".".join(base + ([node.module] if node.module else []))
    else:
        root = node.module or ""
    return [root] + [f"{root}.{a.name}" for a in node.names]


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the project modules it imports (a package's own ``__init__`` excluded for its children)."""
    mods = _modules(root)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            for t in _targets(m, p, node):
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if not t or t == m:
                    continue
                if mods[t].name == "__init__.py" and m.startswith(t + "."):
                    continue  # a submodule naming its own package
                graph[m].add(t)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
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


def upward_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    rank = {p: i for i, p in enumerate(LAYERS)}
    return sorted((a, b) for a, targets in graph.items() for b in targets
                  if rank[b.split(".")[0]] > rank[a.split(".")[0]])


def room_of(module: str) -> str | None:
    """The room of a ``comparisons`` module (``None`` for the package's ``__init__`` / ``__main__``)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in ROOMS else None


def upward_room_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    rank = {r: i for i, r in enumerate(ROOMS)}
    out = []
    for a, targets in graph.items():
        ra = room_of(a) if a.startswith("comparisons.") else None
        if ra is None:
            continue
        for b in targets:
            rb = room_of(b) if b.startswith("comparisons.") else None
            if rb is not None and rank[rb] > rank[ra]:
                out.append((a, b))
    return sorted(out)


def private_imports(root: Path = ROOT) -> list[tuple[str, str]]:
    """(module, imported name) for every ``from X import _name`` / ``X._name`` of another project module."""
    mods = _modules(root)
    found = []
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        found.append((m, f"{node.module or '.'}.{a.name}"))
    return sorted(found)


def test_comparisons_modules_live_in_rooms():
    loose = sorted(m for m in _modules(ROOT) if m.startswith("comparisons.") and room_of(m) is None
                   and m != "comparisons.__main__")
    assert not loose, f"modules of comparisons outside its rooms {ROOMS}: {loose}"


def test_rooms_import_only_downward():
    bad = upward_room_imports(import_graph())
    assert not bad, f"upward imports between the rooms of comparisons (module -> imported): {bad}"


def test_no_private_name_imported_across_modules():
    bad = private_imports()
    assert not bad, f"private names imported from another module (module, name): {bad}"


def test_layers_import_only_downward():
    bad = upward_imports(import_graph())
    assert not bad, f"upward imports (module -> imported): {bad}"


def test_no_import_cycles():
    found = cycles(import_graph())
    assert not found, f"modules that import each other (directly or through others): {found}"


def test_checker_finds_planted_cycle_and_upward_import(tmp_path):
    """The checker itself: a planted cycle through a third module and an upward import are found."""
    for pkg in LAYERS:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "linear_models" / "a.py").write_text("from . import b\n")
    (tmp_path / "linear_models" / "b.py").write_text("def f():\n    from .c import g\n")
    (tmp_path / "linear_models" / "c.py").write_text("import linear_models.a\nfrom comparisons import x\n")
    (tmp_path / "linear_models" / "d.py").write_text("from .a import q\n")  # no cycle through d
    g = import_graph(tmp_path)
    assert cycles(g) == [["linear_models.a", "linear_models.b", "linear_models.c"]], cycles(g)
    assert upward_imports(g) == [("linear_models.c", "comparisons")], upward_imports(g)


def test_checker_finds_planted_room_inversion_and_private_import(tmp_path):
    """The room order and the private-name rule find a planted report -> harness import and a ``_name`` import."""
    for pkg in LAYERS:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    for room in ("report", "harness"):
        (tmp_path / "comparisons" / room).mkdir()
        (tmp_path / "comparisons" / room / "__init__.py").write_text("")
    (tmp_path / "comparisons" / "harness" / "verdict.py").write_text("def _rule():\n    pass\n")
    (tmp_path / "comparisons" / "report" / "page.py").write_text(
        "from comparisons.harness.verdict import _rule\n")
    g = import_graph(tmp_path)
    assert upward_room_imports(g) == [("comparisons.report.page", "comparisons.harness.verdict")], g
    assert private_imports(tmp_path) == [("comparisons.report.page", "comparisons.harness.verdict._rule")]
