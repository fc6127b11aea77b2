"""The documentation stays true to the tree: a short README that links every page, links
that resolve, module paths that exist, and no request numbers a reader cannot open.

Checked on the real tree and, for each rule, on a planted tree in ``tmp_path`` where the
rule must fire (a checker that finds nothing on a broken tree would pass forever).

* ``README.md`` has at most ``README_MAX_LINES`` lines and links every ``docs/*.md`` page.
* Every relative link and image in ``README.md``, ``CHANGELOG.md`` and ``docs/*.md`` points
  to an existing file, and an ``#anchor`` to a heading of that file (GitHub's slugs).
* Every module path written in backticks in ``README.md`` and ``docs/*.md`` exists:
  ``comparisons/x/y.py`` (or a folder, or a module without ``.py``) as a path, and
  ``comparisons.x.y`` as a module; a dotted name may end in a name defined at the top of
  the longest module it starts with (``comparisons.harness.validation.predict``).
  ``CHANGELOG.md`` is not checked for module paths: it names the old paths on purpose.
* In the tables of ``docs/ARCHITECTURE.md`` whose first cell is a folder (```comparisons/harness/```),
  every file written in that row (```sweep.py```, ```baselines/glider.json```) exists in that folder.
* No ``issue 7`` / ``issue #7`` / "the issue" in README, changelog or docs: say the reason.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The README is the front door: what rotorstab is, the two quick-start commands, one
#: picture, the command table, the exit-status contract and where to read on. The
#: reference lives in docs/; 200 lines hold the front door with room to spare (it is 123),
#: while the reference it replaced was 787 lines, so a page growing past this is the
#: reference creeping back in.
README_MAX_LINES = 200

#: Top-level packages whose names, in backticks, are taken as module paths to check.
PACKAGES = ("physical_description", "linear_models", "mbs_models", "comparisons")
#: Other top-level folders whose paths, in backticks, are checked as paths.
FOLDERS = ("tests", "benchmarks", "csrc", "docs")

_FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.M | re.S)
_INLINE_CODE = re.compile(r"`[^`\n]*`")
_CODE_SPAN = re.compile(r"`([^`\n]+)`")
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.M)
_DOTTED = re.compile(r"(?:%s)(?:\.[A-Za-z_]\w*)+" % "|".join(PACKAGES))
_PATH = re.compile(r"(?:%s)/[\w./\-]*" % "|".join(PACKAGES + FOLDERS))
_ROW_FILE = re.compile(r"[\w./\-]+\.(?:py|json|toml)|[\w\-]+/")
_ISSUE = re.compile(r"\bissue\s?#?\d|\bthe issue\b|\bissue's\b", re.I)


def markdown_files(root: Path) -> list[Path]:
    """README.md, CHANGELOG.md (when present) and every docs/*.md under ``root``."""
    files = [root / "README.md", root / "CHANGELOG.md"]
    return [p for p in files if p.is_file()] + sorted((root / "docs").glob("*.md"))


def prose(text: str) -> str:
    """The markdown without its fenced code blocks (a ``# comment`` there is no heading)."""
    return _FENCE.sub("", text)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(text: str) -> set[str]:
    """The anchors of a page's headings (a repeated heading gets -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    out = set()
    for h in _HEADING.findall(prose(text)):
        s = slug(h)
        n = seen.get(s, 0)
        out.add(s if n == 0 else f"{s}-{n}")
        seen[s] = n + 1
    return out


def relative_links(text: str) -> list[str]:
    """Targets of the links and images outside code (web and mail links left out)."""
    targets = _LINK.findall(_INLINE_CODE.sub("", prose(text)))
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t, re.I)]


def broken_links(root: Path) -> list[str]:
    """``file: target (why)`` for every relative link that does not resolve."""
    bad = []
    for md in markdown_files(root):
        text = md.read_text(encoding="utf-8")
        for target in relative_links(text):
            path, _, anchor = target.partition("#")
            dest = (md.parent / path).resolve() if path else md
            name = md.relative_to(root)
            if not dest.exists():
                bad.append(f"{name}: {target} (no such file)")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text(encoding="utf-8")):
                bad.append(f"{name}: {target} (no such heading)")
    return bad


def unlinked_pages(root: Path) -> list[str]:
    """docs/*.md pages the README does not link to."""
    readme = root / "README.md"
    linked = {(root / t.partition("#")[0]).resolve()
              for t in relative_links(readme.read_text(encoding="utf-8")) if t.partition("#")[0]}
    return [str(p.relative_to(root)) for p in sorted((root / "docs").glob("*.md")) if p.resolve() not in linked]


def top_level_names(path: Path) -> set[str] | None:
    """Names a module defines at its top (``None``: it resolves names lazily by ``__getattr__``)."""
    names: set[str] = set()
    body = list(ast.parse(path.read_text(encoding="utf-8")).body)
    while body:
        node = body.pop(0)
        if isinstance(node, (ast.If, ast.Try)):
            body.extend(node.body + getattr(node, "orelse", []) + getattr(node, "finalbody", [])
                        + [s for h in getattr(node, "handlers", []) for s in h.body])
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return None if "__getattr__" in names else names


def module_file(root: Path, parts: list[str]) -> Path | None:
    """The file of the module ``parts`` (a package's ``__init__.py``), if it exists."""
    base = root.joinpath(*parts)
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def missing_dotted(root: Path, name: str) -> str | None:
    """Why ``a.b.c[.attr]`` does not resolve, or ``None`` if it does."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        f = module_file(root, parts[:k])
        if f is None:
            continue
        if k == len(parts):
            return None
        defined = top_level_names(f)
        if defined is None or parts[k] in defined:
            return None
        return f"{parts[k]!r} is not defined in {'.'.join(parts[:k])}"
    return "no such module"


def missing_path(root: Path, path: str) -> str | None:
    """Why a written path does not exist (a module may be written without its ``.py``)."""
    p = root / path.rstrip("/")
    if p.exists() or p.with_suffix(p.suffix + ".py").is_file():
        return None
    return "no such file or folder"


def module_references(text: str) -> list[str]:
    """Module paths and dotted module names written in backticks, outside code blocks."""
    out = []
    for span in _CODE_SPAN.findall(prose(text)):
        span = span.strip()
        if _DOTTED.fullmatch(span) or _PATH.fullmatch(span):
            out.append(span)
    return out


def missing_modules(root: Path) -> list[str]:
    """``file: name (why)`` for every module path of README and docs/ that does not exist."""
    bad = []
    for md in markdown_files(root):
        if md.name == "CHANGELOG.md":
            continue
        for ref in module_references(md.read_text(encoding="utf-8")):
            why = missing_path(root, ref) if "/" in ref else missing_dotted(root, ref)
            if why:
                bad.append(f"{md.relative_to(root)}: {ref} ({why})")
    return bad


def missing_table_files(root: Path, page: str = "docs/ARCHITECTURE.md") -> list[str]:
    """``folder: name`` for every file named in a table row of ``page`` that is not in the row's folder."""
    bad = []
    for line in prose((root / page).read_text(encoding="utf-8")).splitlines():
        cells = line.strip().strip("|").split("|")
        if not line.lstrip().startswith("|") or len(cells) < 2:
            continue
        folder = _CODE_SPAN.fullmatch(cells[0].strip())
        if not folder or not folder.group(1).endswith("/"):
            continue
        for span in _CODE_SPAN.findall("|".join(cells[1:])):
            top = span.split("/")[0]
            if _ROW_FILE.fullmatch(span) and top not in PACKAGES + FOLDERS and not (root / folder.group(1) / span).exists():
                bad.append(f"{folder.group(1)}: {span}")
    return bad


def readme_too_long(root: Path) -> str | None:
    """Why the README is no front door any more, or ``None``."""
    n = len((root / "README.md").read_text(encoding="utf-8").splitlines())
    return f"README.md has {n} lines (at most {README_MAX_LINES}): move reference to docs/" if n > README_MAX_LINES else None


def issue_references(root: Path) -> list[str]:
    """``file:line: text`` for every request number or "the issue" in the markdown."""
    bad = []
    for md in markdown_files(root):
        for i, line in enumerate(md.read_text(encoding="utf-8").splitlines(), 1):
            if _ISSUE.search(line):
                bad.append(f"{md.relative_to(root)}:{i}: {line.strip()}")
    return bad


# -- the real tree ---------------------------------------------------------------------------

def test_readme_is_a_front_door():
    assert readme_too_long(ROOT) is None


def test_every_relative_link_resolves():
    assert broken_links(ROOT) == []


def test_readme_links_every_docs_page():
    assert unlinked_pages(ROOT) == []


def test_module_paths_in_readme_and_docs_exist():
    assert missing_modules(ROOT) == []


def test_files_in_the_package_tables_exist():
    assert missing_table_files(ROOT) == []


def test_no_issue_numbers_in_the_docs():
    assert issue_references(ROOT) == []


def test_the_real_docs_are_checked():
    """The checks above see the pages and names they are meant to (not an empty list)."""
    files = {p.relative_to(ROOT).as_posix() for p in markdown_files(ROOT)}
    assert {"README.md", "CHANGELOG.md", "docs/ARCHITECTURE.md", "docs/methods.md"} <= files
    refs = module_references((ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8"))
    assert "comparisons.harness.validate.run_validation" in refs
    assert "docs/figures/rundown_waterfall.png" in relative_links((ROOT / "README.md").read_text(encoding="utf-8"))


# -- the checker on planted trees ------------------------------------------------------------

def _tree(tmp_path: Path, readme: str, pages: dict[str, str]) -> Path:
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text(readme, encoding="utf-8")
    for name, text in pages.items():
        (tmp_path / "docs" / name).write_text(text, encoding="utf-8")
    pkg = tmp_path / "comparisons" / "harness"
    pkg.mkdir(parents=True)
    (tmp_path / "comparisons" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "validation.py").write_text("def predict():\n    pass\n\nTOL = 1\n")
    return tmp_path


def test_checker_finds_a_planted_bad_link(tmp_path):
    root = _tree(tmp_path, "[a](docs/a.md) [gone](docs/gone.md) [b](docs/a.md#no-such)\n"
                 "```\n[in code](docs/ignored.md)\n```\n",
                 {"a.md": "# Title\n\n## Real heading\n[up](../README.md) [h](#real-heading) [x](#nowhere)\n"})
    assert broken_links(root) == ["README.md: docs/gone.md (no such file)",
                                  "README.md: docs/a.md#no-such (no such heading)",
                                  "docs/a.md: #nowhere (no such heading)"]


def test_checker_finds_an_unlinked_page(tmp_path):
    root = _tree(tmp_path, "[a](docs/a.md#title)\n", {"a.md": "# Title\n", "orphan.md": "# Orphan\n"})
    assert unlinked_pages(root) == ["docs/orphan.md"]


def test_checker_finds_planted_missing_modules(tmp_path):
    root = _tree(tmp_path, "`comparisons.harness.validation.predict` `comparisons.harness.validation.TOL` "
                 "`comparisons/harness/validation.py` `comparisons/harness/` `comparisons/harness/validation` "
                 "`comparisons.harness.validation.gone` `comparisons.harness.sweep` `comparisons/report/html.py` "
                 "`fem.py` `linear_models.rotor/periodic`\n", {})
    assert missing_modules(root) == [
        "README.md: comparisons.harness.validation.gone ('gone' is not defined in comparisons.harness.validation)",
        "README.md: comparisons.harness.sweep ('sweep' is not defined in comparisons.harness)",
        "README.md: comparisons/report/html.py (no such file or folder)",
    ]


def test_checker_finds_a_planted_missing_file_in_a_table_row(tmp_path):
    root = _tree(tmp_path, "", {"ARCHITECTURE.md": (
        "| room | holds |\n|---|---|\n"
        "| `comparisons/harness/` | `validation.py`, `gone.py`, `sweep/`, `docs/x.md` (rooted: not here) |\n"
        "| not a folder | `other.py` |\n")})
    assert missing_table_files(root) == ["comparisons/harness/: gone.py", "comparisons/harness/: sweep/"]


def test_checker_finds_issue_numbers_and_a_long_readme(tmp_path):
    root = _tree(tmp_path, "x\n" * (README_MAX_LINES + 1),
                 {"a.md": "fine: tissue 3 is a word\nas issue 7 asked\nper Issue #12\nthe issue's targets\n"})
    assert issue_references(root) == ["docs/a.md:2: as issue 7 asked", "docs/a.md:3: per Issue #12",
                                      "docs/a.md:4: the issue's targets"]
    assert readme_too_long(root) == f"README.md has {README_MAX_LINES + 1} lines (at most {README_MAX_LINES}): " \
        "move reference to docs/"
    (root / "README.md").write_text("x\n" * README_MAX_LINES, encoding="utf-8")
    assert readme_too_long(root) is None


def test_slug_follows_github():
    assert slug("General periodic API (`linear_models/periodic.py`)") == "general-periodic-api-linear_modelsperiodicpy"
    assert slug("Tap test (Fig. 3)") == "tap-test-fig-3"
    assert anchors("# A\n## A\n```\n# not a heading\n```\n") == {"a", "a-1"}
