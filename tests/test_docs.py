"""The built documentation, as a reader's browser sees it.

What the tests reject
---------------------
* a page (the index, and one gallery page) that headless chromium cannot render to a
  non-empty screenshot;
* an ``<img>`` on those pages that the browser did not load (``complete`` false or
  ``naturalWidth`` 0 once the page's load event has fired: a missing, empty or corrupt
  file), and, read statically, an ``<img src>`` that is not a non-empty file of the site;
* an internal link (``href`` without a scheme) on any page of the site (``_static/``, the
  theme's own templates, aside) whose file does not exist, or whose ``#fragment`` names no ``id`` in the target page.

``test_checks_reject_a_planted_breakage`` runs the same checks on a page with a missing
image, an empty image and a broken link, and requires all three to be reported: the
checks can fail.

When they run
-------------
* ``docs/_build/html`` absent and ``ALYS_DOCS_BUILD`` unset: skipped, with the reason;
  the tests never build the site unasked.
* ``ALYS_DOCS_BUILD=1`` (the docs block of ``.ci/run``): the site is built first with
  ``python -m sphinx -W -b html docs docs/_build/html`` (a warning fails), and a missing
  chromium **fails** the browser tests instead of skipping them.
* Otherwise, a missing chromium skips the browser tests (the static checks still run).
"""
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import urllib.parse
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
HTML = ROOT / "docs" / "_build" / "html"
#: The pages opened in the browser: the index and one gallery page with several figures.
PAGES = ["index.html", "auto_examples/plot_04_fig4_lattice.html"]
CI_BUILD = os.environ.get("ALYS_DOCS_BUILD") == "1"
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


# ------------------------------------------------------------------------------ helpers

class _Refs(html.parser.HTMLParser):
    """Collects ``img src``, ``a href`` (and ``link href``) and every ``id`` of a page."""

    def __init__(self):
        super().__init__()
        self.images, self.links, self.ids = [], [], set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "name" in a:
            self.ids.add(a["name"])
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])
        if tag in ("a", "link") and a.get("href"):
            self.links.append(a["href"])


def parse(path):
    p = _Refs()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return p


def _internal(url):
    parts = urllib.parse.urlsplit(url)
    return not parts.scheme and not parts.netloc and not url.startswith(("mailto:", "javascript:", "data:"))


def static_image_problems(page):
    """``<img src>`` of ``page`` that are not non-empty files of the site."""
    bad = []
    for src in parse(page).images:
        if src.startswith("data:"):
            continue
        if not _internal(src):
            bad.append(f"{page.name}: external image {src}")
            continue
        target = (page.parent / urllib.parse.unquote(urllib.parse.urlsplit(src).path)).resolve()
        if not target.is_file() or target.stat().st_size == 0:
            bad.append(f"{page.name}: image {src} is missing or empty")
    return bad


def link_problems(pages, root):
    """Internal links of ``pages`` whose file does not exist or whose fragment names no id."""
    bad, ids = [], {}
    for page in pages:
        for href in parse(page).links:
            if not _internal(href) or href.startswith("#") and len(href) == 1:
                continue
            parts = urllib.parse.urlsplit(href)
            target = (page.parent / urllib.parse.unquote(parts.path)).resolve() if parts.path else page.resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                bad.append(f"{page.relative_to(root)}: link {href} -> missing {target}")
                continue
            if parts.fragment and target.suffix == ".html":
                if target not in ids:
                    ids[target] = parse(target).ids
                if urllib.parse.unquote(parts.fragment) not in ids[target]:
                    bad.append(f"{page.relative_to(root)}: link {href} -> no id {parts.fragment!r}")
    return bad


#: Appended to a copy of the page: once loaded, it writes every image's state into the DOM.
_PROBE = """<script>
window.addEventListener("load", function () {
  var out = [];
  document.querySelectorAll("img").forEach(function (im) {
    out.push({src: im.getAttribute("src"), ok: im.complete && im.naturalWidth > 0});
  });
  var pre = document.createElement("pre");
  pre.id = "alys-image-probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def browser():
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


def _run_browser(exe, *args, timeout=120):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
           "--hide-scrollbars", "--virtual-time-budget=15000", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def browser_image_problems(exe, page):
    """Images of ``page`` that chromium did not load (opened from a copy beside it)."""
    probe = page.with_name(f".probe-{page.name}")
    text = page.read_text(encoding="utf-8")
    probe.write_text(text.replace("</body>", _PROBE + "</body>") if "</body>" in text else text + _PROBE,
                     encoding="utf-8")
    try:
        out = _run_browser(exe, "--dump-dom", probe.as_uri())
    finally:
        probe.unlink()
    m = re.search(r'<pre id="alys-image-probe"[^>]*>(.*?)</pre>', out.stdout, re.S)
    if not m:
        return [f"{page.name}: the browser did not report its images (exit {out.returncode}): "
                f"{out.stderr[-500:]}"]
    images = json.loads(html.unescape(m.group(1)))
    return [f"{page.name}: the browser did not load image {im['src']}" for im in images if not im["ok"]]


def screenshot(exe, page, png):
    out = _run_browser(exe, f"--screenshot={png}", "--window-size=1280,1600", page.as_uri())
    assert png.is_file() and png.stat().st_size > 1000, \
        f"no screenshot of {page} (exit {out.returncode}): {out.stderr[-500:]}"


# ----------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def site():
    """The built site; built here only when ALYS_DOCS_BUILD=1."""
    if CI_BUILD:
        cmd = [sys.executable, "-m", "sphinx", "-W", "-b", "html", "docs", "docs/_build/html"]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        assert done.returncode == 0, f"{' '.join(cmd)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-5000:]}"
    if not (HTML / "index.html").is_file():
        pytest.skip("docs/_build/html is not built: run `python -m sphinx -W -b html docs docs/_build/html`, "
                    "or set ALYS_DOCS_BUILD=1 to build it here")
    return HTML


@pytest.fixture(scope="module")
def chromium():
    exe = browser()
    if exe is None:
        message = f"no headless browser found (tried {', '.join(BROWSERS)}); apt-get install chromium"
        if CI_BUILD:
            pytest.fail(message)
        pytest.skip(message)
    return exe


# -------------------------------------------------------------------------------- tests

@pytest.mark.parametrize("name", PAGES)
def test_page_renders_with_every_image(site, chromium, name, tmp_path):
    page = site / name
    assert page.is_file(), f"{name} was not built"
    screenshot(chromium, page, tmp_path / "page.png")
    problems = static_image_problems(page) + browser_image_problems(chromium, page)
    if name.startswith("auto_examples/"):
        assert parse(page).images, f"{name} shows no figure"
    assert not problems, "\n".join(problems)


def test_no_broken_internal_link(site):
    pages = sorted(p for p in site.rglob("*.html")
                   if not p.name.startswith(".probe-") and "_static" not in p.relative_to(site).parts)
    assert len(pages) > 20, f"only {len(pages)} pages built"
    problems = link_problems(pages, site)
    assert not problems, f"{len(problems)} broken internal links:\n" + "\n".join(problems[:50])


def test_gallery_pages_each_end_in_a_figure(site):
    examples = sorted((ROOT / "docs" / "examples").glob("plot_*.py"))
    assert examples
    for ex in examples:
        page = site / "auto_examples" / f"{ex.stem}.html"
        assert page.is_file(), f"{ex.name} has no page"
        assert any("sphx_glr_" in src and src.endswith(".png") for src in parse(page).images), \
            f"{page.name} shows no figure"


def test_checks_reject_a_planted_breakage(chromium, tmp_path):
    """A page with a missing image, an empty image and a broken link fails every check."""
    good = tmp_path / "good.png"
    shutil.copy(ROOT / "benchmarks" / "results" / "tradeoff.png", good)
    (tmp_path / "empty.png").write_bytes(b"")
    page = tmp_path / "page.html"
    page.write_text('<html><body><img src="good.png"><img src="missing.png"><img src="empty.png">'
                    '<a href="nowhere.html">x</a><a href="page.html#no-such-id">y</a>'
                    '<a href="good.png">z</a></body></html>', encoding="utf-8")
    static = static_image_problems(page)
    assert any("missing.png" in p for p in static) and any("empty.png" in p for p in static)
    assert not any("good.png" in p for p in static)
    seen = browser_image_problems(chromium, page)
    assert any("missing.png" in p for p in seen) and any("empty.png" in p for p in seen), seen
    assert not any("good.png" in p for p in seen), seen
    links = link_problems([page], tmp_path)
    assert any("nowhere.html" in p for p in links) and any("no-such-id" in p for p in links), links
    assert not any("good.png" in p for p in links)
