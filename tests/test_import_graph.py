"""The import graph of the four packages: layers import only downward, and no module imports
itself back through others (no cycle), counting imports inside functions too.

Layers, bottom up: ``physical_description`` < ``linear_models`` < ``mbs_models`` < ``comparisons``.
(Which parts of ``linear_models`` the multibody side may use is checked in ``test_mbs_model.py``.)
Inside ``comparisons`` the rooms are ordered the same way, bottom up: ``results`` (schema,
JSON, defaults, limits) < ``testlab`` (signal processing) < ``report`` (renders, decides
nothing) < ``harness`` (numerics bridges, verdicts, the validate job) < ``campaign`` < ``cli``;
every module of ``comparisons`` lives in one of them (only the package ``__init__`` and
``__main__`` sit at its top). No module imports a name starting with ``_`` from another module,
by name or as an attribute of the imported module, benchmarks included (tests are not checked:
see ``private_imports`` for why).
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


# A top-level module whose own name starts with ``_`` is private to the one project module that
# documents it, and importing it there is not a reach into another module's internals:
# ``_rotorstab_hill`` is the compiled kernel built from csrc/rotorstab_hill.c, named with an
# underscore so that users call it through ``linear_models.hill_tracking`` (its reference
# implementation, which checks its ABI), the only module that imports it.
PRIVATE_MODULE_IMPORTERS = {"_rotorstab_hill": "linear_models.hill_tracking"}


def _scripts(root: Path) -> dict[str, Path]:
    """The benchmarks as modules named as they import each other (``bench_validate``: they put
    ``benchmarks/`` on ``sys.path``)."""
    return {p.stem: p for p in sorted((root / "benchmarks").glob("*.py"))}


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _module_aliases(name: str, path: Path, tree: ast.AST, known: set[str]) -> dict[str, str]:
    """Local name -> the project module it is bound to, for ``import a.b as x``, ``import a.b``
    (binds ``a``), ``from a import b`` / ``from . import b`` (``b`` a module) and
    ``x = importlib.import_module("a.b")``."""
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    aliases[a.asname] = a.name
                else:
                    aliases[a.name.split(".")[0]] = a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            root = _targets(name, path, node)[0]
            for a in node.names:
                aliases[a.asname or a.name] = f"{root}.{a.name}" if root else a.name
        elif (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)
              and isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Attribute)
              and node.value.func.attr == "import_module" and node.value.args
              and isinstance(node.value.args[0], ast.Constant) and isinstance(node.value.args[0].value, str)):
            aliases[node.targets[0].id] = node.value.args[0].value
    return {k: v for k, v in aliases.items() if v in known}


def _dotted(node: ast.AST) -> list[str] | None:
    """``a.b.c`` as ``["a", "b", "c"]`` (``None`` unless a chain of names)."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return [node.id] + parts[::-1]


def private_imports(root: Path = ROOT) -> list[tuple[str, str]]:
    """(module, private name) for every use of another project module's ``_name``.

    Checked in the four packages and in ``benchmarks/`` (which import the packages and each
    other): ``from X import _name``, attribute access on an imported project module
    (``import linear_models.hill as H; H._companion``, ``from linear_models import hill_tracking
    as ht; ht._modal``, a module bound by ``importlib.import_module``), assignments to such an
    attribute included, and the import of a module whose own name starts with ``_`` (except the
    compiled kernel by its one documented importer, ``PRIVATE_MODULE_IMPORTERS``). A name
    meant for other modules is public and documented; one that is not stays inside its module.

    ``tests/`` is not checked: a unit test pins its module's internals against independent
    references (the numpy block recursion against the compiled kernel and the dense
    determinant, the certificate on planted near-degenerate roots), which the public
    functions cannot isolate, and no module imports a test, so a test's reach into the module
    it tests is no dependency between modules. A helper that tests *and* benchmarks or other
    modules need is made public instead.
    """
    mods = {**_modules(root), **_scripts(root)}
    known = set(mods)
    found = []
    for m, p in mods.items():
        tree = ast.parse(p.read_text(encoding="utf-8"))
        aliases = _module_aliases(m, p, tree, known)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                for a in node.names:
                    if _is_private(a.name):
                        found.append((m, f"{node.module or '.'}.{a.name}"))
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                for n in names:
                    top = n.split(".")[0]
                    if _is_private(top) and PRIVATE_MODULE_IMPORTERS.get(top) != m:
                        found.append((m, n))
            elif isinstance(node, ast.Attribute) and _is_private(node.attr):
                chain = _dotted(node.value)
                if chain and chain[0] in aliases:
                    target = ".".join([aliases[chain[0]]] + chain[1:])
                    if target in known and target != m:
                        found.append((m, f"{target}.{node.attr}"))
    return sorted(set(found))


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


def test_checker_finds_planted_private_attribute_access(tmp_path):
    """Attribute access on an imported module (``as`` alias, ``from pkg import mod``, relative,
    ``importlib.import_module``, assignment) and a private top-level module are found, in the
    packages and in a benchmark; the kernel's one documented importer and a module's own
    private names are not."""
    for pkg in LAYERS:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "linear_models" / "hill_tracking.py").write_text(
        "import _rotorstab_hill\n_KERNEL = None\ndef _modal():\n    return _KERNEL\n")
    (tmp_path / "linear_models" / "hill.py").write_text(
        "from . import hill_tracking as ht\nx = ht._modal()\n")
    (tmp_path / "linear_models" / "floquet.py").write_text("import _rotorstab_hill\n")
    (tmp_path / "linear_models" / "public.py").write_text(
        "import linear_models.hill_tracking\nfrom linear_models import hill_tracking\n"
        "y = hill_tracking.CoefficientFamily\nclass A:\n    def f(self):\n        return self._g\n")
    (tmp_path / "benchmarks" / "bench_b.py").write_text("def _export():\n    pass\n")
    (tmp_path / "benchmarks" / "bench_a.py").write_text(
        "import importlib\nimport bench_b\nimport linear_models.hill_tracking as H\n"
        "T = importlib.import_module('linear_models.hill_tracking')\n"
        "H._KERNEL = None\nT._modal()\nbench_b._export()\n")
    (tmp_path / "linear_models" / "dotted.py").write_text(
        "import linear_models.hill_tracking\nlinear_models.hill_tracking._modal()\n")
    assert private_imports(tmp_path) == [
        ("bench_a", "bench_b._export"),
        ("bench_a", "linear_models.hill_tracking._KERNEL"),
        ("bench_a", "linear_models.hill_tracking._modal"),
        ("linear_models.dotted", "linear_models.hill_tracking._modal"),
        ("linear_models.floquet", "_rotorstab_hill"),
        ("linear_models.hill", "linear_models.hill_tracking._modal"),
    ], private_imports(tmp_path)


#: File names that every package has by design (a package's front door, ``python -m`` entry).
SHARED_BASENAMES = frozenset({"__init__.py", "__main__.py"})


def duplicate_basenames(root: Path = ROOT) -> dict[str, list[str]]:
    """Module file names used more than once across :data:`LAYERS` (``__init__``/``__main__``
    excepted), each with its paths relative to ``root``."""
    seen: dict[str, list[str]] = {}
    for pkg in LAYERS:
        for p in sorted((root / pkg).rglob("*.py")):
            if p.name not in SHARED_BASENAMES:
                seen.setdefault(p.name, []).append(p.relative_to(root).as_posix())
    return {name: paths for name, paths in seen.items() if len(paths) > 1}


def test_module_file_names_are_unique_across_the_packages():
    """One file name per concept: a reader who meets ``results.py`` knows which file is meant."""
    dup = duplicate_basenames()
    assert not dup, f"module file names used more than once: {dup}"


def test_duplicate_basenames_finds_a_repeated_name(tmp_path):
    """The check sees a name repeated in two packages and ignores the package files."""
    for pkg in LAYERS:
        (tmp_path / pkg / "sub").mkdir(parents=True)
        (tmp_path / pkg / "__init__.py").write_text("")
        (tmp_path / pkg / "sub" / "__init__.py").write_text("")
    (tmp_path / "linear_models" / "results.py").write_text("")
    (tmp_path / "comparisons" / "sub" / "results.py").write_text("")
    (tmp_path / "comparisons" / "sub" / "__main__.py").write_text("")
    (tmp_path / "mbs_models" / "__main__.py").write_text("")
    assert duplicate_basenames(tmp_path) == {
        "results.py": ["linear_models/results.py", "comparisons/sub/results.py"]}
