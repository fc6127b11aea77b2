"""Generic self-contained HTML report: a page built as data (sections), then rendered.

A page module (:mod:`comparisons.report.validate_page`, :mod:`comparisons.campaign.page`)
turns a results payload into :class:`Section` objects; this module only renders them::

    sections = [Section("Summary", paragraphs=("...",), tables=(Table(...),))]
    html = render_html(sections, title="rotorstab validation")
    save_figures(figures, out_dir)                       # writes <name>.png and <name>.svg
    write_report(out_dir, html)                          # writes report.html

Only :func:`save_figures` and :func:`write_report` touch the file system. All text in a
section (titles, paragraphs, cells, captions) is HTML-escaped at render time; figures are
embedded as base64 PNG ``<img>`` so the page has no external resources. The cell formatters
(:func:`fmt`, :func:`fmt_complex`, :func:`num`, :func:`esc`, :func:`kv_table`) are public so
that every page formats numbers the same way.
"""

from __future__ import annotations

import base64
import html as _html
import io
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = [
    "ReportError",
    "Table",
    "EmbeddedFigure",
    "Section",
    "embed_figure",
    "render_html",
    "save_figures",
    "write_report",
    "esc",
    "num",
    "fmt",
    "fmt_complex",
    "kv_table",
    "safe_name",
    "EMBED_DPI",
    "SAVE_DPI",
]

#: Resolution of the PNGs embedded in the HTML page (small page, still readable).
EMBED_DPI = 110
#: Resolution of the PNG files written by :func:`save_figures`.
SAVE_DPI = 150


class ReportError(ValueError):
    """Report input (results dict, sections, output directory) is unusable."""


# ---------------------------------------------------------------------------------------
# report data model
# ---------------------------------------------------------------------------------------
def _tuple(x: Iterable[Any] | None) -> tuple:
    return tuple(x) if x is not None else ()


@dataclass(frozen=True)
class Table:
    """A table of plain values; every cell is escaped at render time.

    Parameters
    ----------
    columns : sequence of str
        Header cells.
    rows : sequence of sequences
        Cell values (str, int, float, bool, None); floats are formatted with ``'.6g'``,
        None/NaN shown as an em dash.
    caption : str
        Caption shown above the table.
    row_classes : sequence of str
        Optional CSS class per row: ``"good"``, ``"bad"``, ``"failed"`` or ``""``.
    collapsed : bool
        Render inside a closed ``<details>`` element (for long tables).
    align_numbers : bool
        Right-align cells that read as numbers (columns of numbers); off for key/value
        tables, whose value column mixes numbers and text.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    caption: str = ""
    row_classes: tuple[str, ...] = ()
    collapsed: bool = False
    align_numbers: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(str(c) for c in self.columns))
        object.__setattr__(self, "rows", tuple(tuple(r) for r in self.rows))
        object.__setattr__(self, "row_classes", _tuple(self.row_classes))
        n = len(self.columns)
        for i, r in enumerate(self.rows):
            if len(r) != n:
                raise ReportError(f"Table {self.caption!r}: row {i} has {len(r)} cells, expected {n}")


@dataclass(frozen=True)
class EmbeddedFigure:
    """A figure already rendered to a base64 PNG (so sections are plain data)."""

    name: str
    caption: str
    png_base64: str


@dataclass(frozen=True)
class Section:
    """One report section.

    Parameters
    ----------
    title : str
        Heading (escaped).
    paragraphs : sequence of str
        Plain-text paragraphs (escaped).
    tables, figures : sequences of :class:`Table` / :class:`EmbeddedFigure`
    bullets : sequence of str
        Plain-text list items (escaped).
    html_body : str
        Trusted, already-escaped HTML placed first in the section. Only a page module
        builds it (e.g. the verdict banner); never put unescaped user text here.
    """

    title: str
    paragraphs: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    figures: tuple[EmbeddedFigure, ...] = ()
    bullets: tuple[str, ...] = ()
    html_body: str = ""

    def __post_init__(self) -> None:
        for name in ("paragraphs", "tables", "figures", "bullets"):
            object.__setattr__(self, name, _tuple(getattr(self, name)))


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def esc(x: Any) -> str:
    """``str(x)`` HTML-escaped, quotes included (safe in text and in attribute values)."""
    return _html.escape(str(x), quote=True)


def num(x: Any) -> float:
    """``x`` as a float; NaN for None, bools and anything that does not convert."""
    if x is None or isinstance(x, bool):
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def fmt(x: Any, spec: str = ".6g") -> str:
    """Format a cell: floats with ``spec``, None/NaN as an em dash, bools as yes/no."""
    if x is None:
        return "\u2014"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "\u2014" if math.isnan(x) else format(x, spec)
    if isinstance(x, int):
        return str(x)
    if isinstance(x, (list, tuple)):  # complex [re, im] pairs are formatted by fmt_complex only
        return ", ".join(fmt(v, spec) for v in x)
    return str(x)


def fmt_complex(z: Any) -> str:
    """A stored complex ``[re, im]`` pair as ``'re + imj'``; other values as :func:`fmt`."""
    if not isinstance(z, (list, tuple)) or len(z) != 2:
        return fmt(z)
    re_, im = num(z[0]), num(z[1])
    if not (math.isfinite(re_) and math.isfinite(im)):
        return "\u2014"
    return f"{re_:.6g} {'+' if im >= 0 else '-'} {abs(im):.6g}j"


def _flatten(d: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Nested dict -> [(dotted.key, value)] (lists kept as values)."""
    out: list[tuple[str, Any]] = []
    if isinstance(d, Mapping):
        for k in d:
            key = f"{prefix}.{k}" if prefix else str(k)
            v = d[k]
            if isinstance(v, Mapping):
                out.extend(_flatten(v, key))
            else:
                out.append((key, v))
    return out


#: Lists longer than this are summarised (count, min, max) in key/value tables.
_MAX_LIST_CELL = 12


def _fmt_setting(v: Any) -> str:
    if isinstance(v, (list, tuple)) and len(v) > _MAX_LIST_CELL:
        nums = [num(x) for x in v]
        fin = [x for x in nums if math.isfinite(x)]
        if len(fin) == len(v):
            return f"{len(v)} values from {min(fin):.6g} to {max(fin):.6g}"
        return f"{len(v)} values: " + ", ".join(fmt(x) for x in v[:_MAX_LIST_CELL]) + ", ..."
    return fmt(v)


def kv_table(d: Any, caption: str) -> Table | None:
    """Key/value :class:`Table` of a nested dict (dotted keys, long lists summarised); None if empty."""
    rows = _flatten(d)
    if not rows:
        return None
    return Table(("key", "value"), [(k, _fmt_setting(v)) for k, v in rows], caption=caption,
                 align_numbers=False)


def safe_name(name: str) -> str:
    """``name`` reduced to ``[A-Za-z0-9_.-]`` (a file stem or an HTML id); ``'figure'`` if nothing is left."""
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._")
    return s or "figure"


def _png_bytes(fig: Figure, dpi: int) -> bytes:
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def embed_figure(fig: Figure, name: str, caption: str = "", dpi: int = EMBED_DPI) -> EmbeddedFigure:
    """Render ``fig`` to an in-memory PNG and wrap it for a :class:`Section` (no file I/O)."""
    if not isinstance(fig, Figure):
        raise ReportError(f"figure {name!r} is a {type(fig).__name__}, not a matplotlib Figure")
    data = base64.b64encode(_png_bytes(fig, dpi)).decode("ascii")
    return EmbeddedFigure(name=str(name), caption=str(caption), png_base64=data)



# ---------------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------------
_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1200px; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .1em; margin-top: 1.8em; }
nav ul { columns: 2; }
.verdict { display: inline-block; padding: .5em 1.2em; border-radius: 8px; font-size: 2em;
           font-weight: bold; color: #fff; margin: .3em 0; }
.verdict .label { font-size: .5em; font-weight: normal; margin-right: .8em; opacity: .85; }
.verdict.good { background: #2e7d32; } .verdict.bad { background: #c62828; }
.verdict.unknown { background: #757575; }
.facts { font-size: 1.1em; } .meta { color: #666; font-size: .9em; }
table { border-collapse: collapse; margin: .6em 0 1.2em 0; font-size: .88em; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: .3em 0; }
th, td { border: 1px solid #ccc; padding: .25em .5em; text-align: left; vertical-align: top; }
th { background: #eee; text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.good td { background: #e8f5e9; } tr.bad td { background: #ffebee; }
tr.failed td { background: #eeeeee; color: #555; font-style: italic; }
.table-wrap { overflow-x: auto; max-width: 100%; }
nav ul ul { columns: 1; font-size: .92em; } nav > ul > li { break-inside: avoid; }
figure { margin: 1em 0 2em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #444; max-width: 900px; }
details summary { cursor: pointer; font-weight: bold; }
"""


#: A cell that reads as a number (or the em dash for "none") is right-aligned.
_NUMERIC_CELL = re.compile(r"^\s*(\u2014|[-+\u2212]?(\d[\d,]*\.?\d*|\.\d+)([eE][-+]?\d+)?(\s*[-+]\s*\S+j)?)\s*$")


def _cell(v: Any, align_numbers: bool) -> str:
    text = fmt(v)
    cls = ' class="num"' if align_numbers and _NUMERIC_CELL.match(text) else ""
    return f"<td{cls}>{esc(text)}</td>"


def _render_table(t: Table) -> str:
    head = "".join(f"<th>{esc(c)}</th>" for c in t.columns)
    body = []
    for i, row in enumerate(t.rows):
        cls = t.row_classes[i] if i < len(t.row_classes) and t.row_classes[i] else ""
        attr = f' class="{esc(cls)}"' if cls else ""
        body.append(f"<tr{attr}>" + "".join(_cell(v, t.align_numbers) for v in row) + "</tr>")
    cap = f"<caption>{esc(t.caption)}</caption>" if t.caption and not t.collapsed else ""
    html = (f'<div class="table-wrap"><table>{cap}<thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table></div>")
    if t.collapsed:
        n = len(t.rows)
        html = (f"<details><summary>{esc(t.caption or 'table')} ({n} row{'' if n == 1 else 's'})"
                f"</summary>{html}</details>")
    return html


def _figure_anchor(f: EmbeddedFigure) -> str:
    return f"fig-{safe_name(f.name)}"


def _render_figure(f: EmbeddedFigure) -> str:
    return (f'<figure id="{esc(_figure_anchor(f))}"><img alt="{esc(f.caption or f.name)}" '
            f'src="data:image/png;base64,{f.png_base64}"/>'
            f"<figcaption><b>{esc(f.name)}</b>: {esc(f.caption)}</figcaption></figure>")


def _section_anchor(title: str, used: set[str]) -> str:
    """Readable, unique id from a section title (``"Mutation tests"`` -> ``mutation-tests``)."""
    base = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"
    anchor, n = base, 2
    while anchor in used:
        anchor, n = f"{base}-{n}", n + 1
    used.add(anchor)
    return anchor


def _toc_entry(s: Section, anchor: str) -> str:
    """Table-of-contents line; a section with figures lists them, so a reader can jump to one."""
    sub = ""
    if s.figures:
        sub = "<ul>" + "".join(f'<li><a href="#{esc(_figure_anchor(f))}">{esc(f.name.replace("_", " "))}'
                               "</a></li>" for f in s.figures) + "</ul>"
    return f'<li><a href="#{esc(anchor)}">{esc(s.title)}</a>{sub}</li>'


def render_html(sections: Sequence[Section], title: str = "rotorstab validation report") -> str:
    """One self-contained HTML page (inline CSS, base64 images, no external resources).

    Parameters
    ----------
    sections : sequence of Section
    title : str
        Page title and top heading (escaped).

    Returns
    -------
    str
        The HTML document.
    """
    parts = []
    toc = []
    used: set[str] = set()
    for i, s in enumerate(sections):
        if not isinstance(s, Section):
            raise ReportError(f"sections[{i}] is a {type(s).__name__}, not a Section")
        anchor = _section_anchor(s.title, used)
        toc.append(_toc_entry(s, anchor))
        body = [f'<section id="{esc(anchor)}"><h2>{esc(s.title)}</h2>']
        if s.html_body:
            body.append(s.html_body)
        body.extend(f"<p>{esc(p)}</p>" for p in s.paragraphs)
        if s.bullets:
            body.append("<ul>" + "".join(f"<li>{esc(b)}</li>" for b in s.bullets) + "</ul>")
        body.extend(_render_table(t) for t in s.tables)
        body.extend(_render_figure(f) for f in s.figures)
        body.append("</section>")
        parts.append("\n".join(body))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
        '<meta name="viewport" content="width=device-width, initial-scale=1"/>\n'
        f"<title>{esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f"<h1>{esc(title)}</h1>\n<nav><ul>{''.join(toc)}</ul></nav>\n"
        + "\n".join(parts)
        + "\n</body>\n</html>\n"
    )


# ---------------------------------------------------------------------------------------
# file output (the only functions that write)
def save_figures(figures: Mapping[str, Figure], directory: str | Path) -> list[Path]:
    """Write every figure as ``<name>.png`` and ``<name>.svg`` into ``directory``.

    The directory is created if needed; names are sanitised to ``[A-Za-z0-9_.-]``.

    Returns
    -------
    list[Path]
        Written paths, PNG then SVG per figure, in the order of ``figures`` (a page module
        returns its figures in its report order).
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, fig in figures.items():
        if not isinstance(fig, Figure):
            raise ReportError(f"figure {name!r} is a {type(fig).__name__}, not a matplotlib Figure")
        if not isinstance(fig.canvas, FigureCanvasAgg):
            FigureCanvasAgg(fig)
        stem = safe_name(name)
        for ext, kw in (("png", {"dpi": SAVE_DPI}), ("svg", {})):
            p = out / f"{stem}.{ext}"
            fig.savefig(p, format=ext, **kw)
            written.append(p)
    return written


def write_report(directory: str | Path, html: str, filename: str = "report.html") -> Path:
    """Write the rendered HTML to ``directory/filename`` (UTF-8) and return the path."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    p = out / filename
    p.write_text(html, encoding="utf-8")
    return p
