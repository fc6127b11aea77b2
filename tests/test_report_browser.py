"""The validation report opened in a real browser: headless Chromium driven by Playwright.

What a reader of ``report.html`` meets, checked where it happens: every image decodes,
every internal link lands on an element, the console stays clean, the verdict and the
per-speed table are on the page, and nothing is fetched from outside (the page must work
offline: every request that is not ``file:`` or ``data:`` is aborted and recorded).

The payload is ``results.json`` of a real run of the pipeline, stored compressed in
``tests/data`` so the default suite does not pay for a multibody run::

    rotorstab validate --speeds-rpm 1299 --quick --workers 1 --out OUT
    python -c "import json, lzma, sys; d = json.load(open('OUT/results.json')); \\
        open('tests/data/validate_quick_1299rpm.results.json.xz', 'wb').write( \\
        lzma.compress(json.dumps(d, separators=(',', ':')).encode(), preset=9))"

(rerun that when the results schema changes). The ``slow`` test does the run itself and
checks its own ``report.html``.

Playwright's own browser download cannot work here, so it drives the system Chromium
(``apt-get install chromium``; ``.ci/run`` installs it). Without a Chromium executable the
tests skip and say so; a missing ``playwright`` package is an error (it is in the test
extra). A full-page screenshot is saved under pytest's ``tmp_path`` and, when
``ROTORSTAB_ARTIFACTS`` is set, copied there.
"""

from __future__ import annotations

import json
import lzma
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

from comparisons.report import html as report
from comparisons.report import validate_page

from comparisons.results import schema

#: The stored payload (see the module docstring for how it was made).
FIXTURE = Path(__file__).parent / "data" / "validate_quick_1299rpm.results.json.xz"
#: Executables tried for the system browser, in order.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
#: Page load budget in ms: a 1 MB local page with inline PNGs loads in well under a second;
#: the margin is for 2 shared cores.
PAGE_TIMEOUT_MS = 60_000
#: Viewport of the screenshot: a laptop screen, the width the CSS (max-width 1200 px) is for.
VIEWPORT = {"width": 1280, "height": 900}
#: Smallest rendered width of a figure, in CSS pixels: below that a figure is unreadable.
MIN_FIGURE_WIDTH_PX = 400
#: Schemes a self-contained page may load.
LOCAL_SCHEMES = ("file:", "data:")
REPO_ROOT = Path(__file__).resolve().parents[1]


def _chromium() -> str | None:
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


CHROMIUM = _chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason=f"no Chromium executable on PATH (tried {', '.join(CHROMIUM_NAMES)}); "
    "install it with `apt-get install chromium` (.ci/run does)")


def _build_report(results: dict, out: Path) -> Path:
    """report.html as the pipeline writes it; any warning (a figure skipped, a schema
    mismatch) fails: every figure of a real run must render."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures = validate_page.build_validation_figures(results)
        html = report.render_html(validate_page.build_validation_report(results, figures),
                                  title="rotorstab validation")
    return report.write_report(out, html)


def _keep_artefact(path: Path) -> None:
    target = os.environ.get("ROTORSTAB_ARTIFACTS")
    if target:
        Path(target).mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, Path(target) / path.name)


def _inspect(page_path: Path, screenshot: Path) -> dict:
    """Open the page offline in headless Chromium and collect what the checks need."""
    external, console_errors = [], []

    def route(r):
        if r.request.url.startswith(LOCAL_SCHEMES):
            r.continue_()
        else:
            external.append(r.request.url)
            r.abort()

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport=VIEWPORT)
            page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: console_errors.append(str(e)))
            page.route("**/*", route)
            page.goto(page_path.as_uri(), wait_until="load", timeout=PAGE_TIMEOUT_MS)
            facts = page.evaluate("""() => ({
                images: Array.from(document.images).map(i => ({
                    alt: i.alt, complete: i.complete, natural: i.naturalWidth,
                    shown: i.getBoundingClientRect().width})),
                links: Array.from(document.querySelectorAll('a[href^="#"]')).map(a => ({
                    href: a.getAttribute('href'),
                    found: document.getElementById(decodeURIComponent(a.getAttribute('href').slice(1))) !== null})),
                verdict: (document.querySelector('.verdict .value') || {}).textContent || null,
                tables: Array.from(document.querySelectorAll('table')).map(t => ({
                    caption: t.caption ? t.caption.textContent : '',
                    rows: t.tBodies.length ? t.tBodies[0].rows.length : 0})),
                overflow: document.documentElement.scrollWidth - document.documentElement.clientWidth,
            })""")
            page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    facts["external"] = external
    facts["console_errors"] = console_errors
    return facts


def _check(facts: dict, results: dict) -> None:
    assert facts["external"] == [], f"page requested external resources: {facts['external']}"
    assert facts["console_errors"] == [], f"console errors: {facts['console_errors']}"
    imgs = facts["images"]
    assert imgs, "no figure on the page"
    broken = [i["alt"] for i in imgs if not (i["complete"] and i["natural"] > 0)]
    assert not broken, f"images that do not decode: {broken}"
    small = [(i["alt"], i["shown"]) for i in imgs if i["shown"] < MIN_FIGURE_WIDTH_PX]
    assert not small, f"figures shown narrower than {MIN_FIGURE_WIDTH_PX} px: {small}"
    assert facts["links"], "no internal link (table of contents) on the page"
    dead = [a["href"] for a in facts["links"] if not a["found"]]
    assert not dead, f"internal links to no element: {dead}"
    assert facts["verdict"] == results["summary"]["verdict"], "verdict banner missing or wrong"
    per_speed = [t for t in facts["tables"] if "per speed" in t["caption"]]
    assert len(per_speed) == 1, f"per-speed table missing: captions {[t['caption'] for t in facts['tables']]}"
    assert per_speed[0]["rows"] == len(results["speeds"]), "one row per speed expected"
    assert facts["overflow"] <= 0, f"page scrolls sideways by {facts['overflow']} px at {VIEWPORT['width']} px"


@needs_chromium
def test_stored_pipeline_report_in_chromium(tmp_path):
    results = json.loads(lzma.decompress(FIXTURE.read_bytes()))
    assert (results["schema"], results["kind"]) == (schema.SCHEMA, validate_page.VALIDATE_KIND), \
        f"{FIXTURE.name} predates the results schema: regenerate it (see the module docstring)"
    schema.check(results, FIXTURE.name)
    page = _build_report(results, tmp_path)
    shot = tmp_path / "report_browser.png"
    facts = _inspect(page, shot)
    assert shot.is_file() and shot.stat().st_size > 0
    _keep_artefact(shot)
    _check(facts, results)


@needs_chromium
@pytest.mark.slow
def test_fresh_validate_report_in_chromium(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    run = subprocess.run([sys.executable, "-m", "comparisons", "validate", "--speeds-rpm", "1299",
                          "--quick", "--workers", "1", "--out", str(out)],
                         cwd=REPO_ROOT, env=env, capture_output=True, text=True, check=False)
    assert run.returncode in (0, 1), f"validate failed (exit {run.returncode}):\n{run.stderr}"
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    shot = tmp_path / "report_browser_fresh.png"
    facts = _inspect(out / "report.html", shot)
    _keep_artefact(shot)
    _check(facts, results)
