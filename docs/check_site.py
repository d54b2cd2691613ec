"""Build the documentation site and look at it as a reader would, in a headless Chromium.

    python docs/check_site.py OUT                      # build into OUT/site, screenshots into OUT/
    python docs/check_site.py OUT --mathjax DIR        # MathJax from a local copy instead of its CDN
    python docs/check_site.py OUT --no-build           # check an OUT/site built before

A tool for whoever changes the site, not a test (CI has no browser). It needs the docs extra
(``pip install -e ".[docs]"``), playwright (``pip install playwright``, used only to drive the browser) and
Debian's Chromium (``apt-get install -y chromium``; playwright's own browser download is not used).

It builds the site as README.md says (``sphinx-build -W -b html``, warnings as errors), serves it on
127.0.0.1, and then

- checks every relative link and image of every HTML page: the file exists, and so does the ``#anchor``
  of a link to a page;
- opens every page in the browser, and the search page searching for "angular" (which must find
  something), and on each checks that every image loaded, that no request failed and that MathJax
  typeset every formula (no raw TeX left, no MathJax error, none wider than the page at 1280 pixels), and
  that no Markdown table is left as text;
- writes the screenshots of the front page, an API entry whose docstring has equations
  (``rolljax.angular_velocity``), the conventions page, a notebook cell with a figure and the search,
  for a person to look at: ``OUT/index.png``, ``OUT/api_angular_velocity.png``, ``OUT/conventions.png``,
  ``OUT/notebook_figure.png`` and ``OUT/search_angular.png``.

Sphinx loads MathJax from its CDN (``mathjax_path``). On a machine without network access pass
``--mathjax DIR``, a ``node_modules`` folder holding ``mathjax`` (version 4, as Sphinx loads) and its font
``@mathjax/mathjax-newcm-font`` (``npm install mathjax@4`` makes one): the browser's requests to the CDN
are then answered from it. Without it, and without network, every formula stays raw TeX and the check
says so. Any other request that leaves 127.0.0.1 is blocked and reported.

Exit status 0 when every check passed, 1 otherwise; the problems are printed and written to
``OUT/problems.txt``.
"""

import argparse
import functools
import html.parser
import http.server
import mimetypes
import pathlib
import shutil
import subprocess
import sys
import threading
import urllib.parse

DOCS = pathlib.Path(__file__).resolve().parent
CDN = "https://cdn.jsdelivr.net/npm/"

# (screenshot, page, what to show: None for the top of the page, or a CSS selector of the element)
PAGES = [
    ("index.png", "index.html", None),
    ("api_angular_velocity.png", "api.html", "dl:has(> dt#rolljax\\.angular_velocity)"),
    ("conventions.png", "conventions.html", None),
    ("notebook_figure.png", "notebooks/01_paper_examples.html", "div.cell:has(div.cell_output img)"),
    ("search_angular.png", "search.html?q=angular", None),
]


class _Links(html.parser.HTMLParser):
    """The ids of a page, and its relative links (``a href``) and resources (``img src``, ...)."""

    def __init__(self):
        super().__init__()
        self.ids, self.links, self.resources = set(), [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("name"):
            self.ids.add(attrs["name"])
        url = attrs.get("href") if tag in ("a", "link") else attrs.get("src") if tag in ("img", "script") else None
        if not url or urllib.parse.urlsplit(url).scheme or url.startswith("//"):
            return
        (self.links if tag == "a" else self.resources).append(url)


def check_links(site: pathlib.Path) -> list[str]:
    """Every relative link and resource of every page of ``site``: the file, and a page's ``#anchor``."""
    pages = {}
    for page in site.rglob("*.html"):
        parser = _Links()
        parser.feed(page.read_text(encoding="utf-8"))
        pages[page] = parser
    problems = []
    for page, parser in sorted(pages.items()):
        name = page.relative_to(site).as_posix()
        for url in parser.links + parser.resources:
            parts = urllib.parse.urlsplit(url)
            target = (page.parent / urllib.parse.unquote(parts.path)).resolve() if parts.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                problems.append(f"{name}: link to a missing file: {url}")
            elif parts.fragment and target in pages and parts.fragment not in pages[target].ids:
                problems.append(f"{name}: link to a missing anchor: {url}")
    return problems


def serve(site: pathlib.Path) -> http.server.ThreadingHTTPServer:
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def cdn_file(url: str, mathjax: pathlib.Path) -> pathlib.Path | None:
    """The local file for a CDN url ``.../npm/[@scope/]package[@version]/path``, if ``mathjax`` has it."""
    parts = url[len(CDN):].split("?", 1)[0].split("/")
    n = 2 if parts[0].startswith("@") else 1  # a scoped package is two parts: @scope/name@version
    package = "/".join(parts[:n - 1] + [parts[n - 1].split("@")[0]])
    file = (mathjax / package / "/".join(parts[n:])).resolve()
    return file if file.is_file() and mathjax.resolve() in file.parents else None


# JavaScript run in each page once it has loaded: wait for MathJax, then say what a reader would see
INSPECT = r"""async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {  // typeset, or 30 s gone
    await Promise.race([MathJax.startup.promise, new Promise(done => setTimeout(done, 30000))]);
  }
  const math = [...document.querySelectorAll('.math')];
  const raw = math.filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.trim().slice(0, 80));
  const errors = [...document.querySelectorAll('mjx-merror')].map(
    e => (e.closest('.math') || e).textContent.trim().slice(0, 80));
  // TeX that never became a formula: a backslash command or a $...$ in the text, outside code and formulas
  const walker = document.createTreeWalker(document.querySelector('article') || document.body, NodeFilter.SHOW_TEXT);
  const tex = [];
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    if (node.parentElement.closest('code, pre, .math, mjx-container, script, style, .highlight, p.context')) {
      continue;  // p.context: a search result's excerpt, the page's text before MathJax, by Sphinx's design
    }
    const m = node.textContent.match(/\\[a-zA-Z]{2,}|\$[^$\s][^$]*\$/);
    if (m) { tex.push(node.textContent.trim().slice(0, 80)); }
  }
  // a Markdown table left as text: a paragraph of |-rows with a |---| line (smartquotes make it |—|)
  const tables = [...document.querySelectorAll('p')].filter(
    p => /^\s*\|.*\|\s*\n\s*\|\s*[-:\u2013\u2014]/.test(p.textContent)).map(p => p.textContent.trim().slice(0, 80));
  // a displayed formula wider than the text column (cut at the right edge, behind a scroll bar)
  const tex_of = m => {  // the TeX that MathJax typeset in an element, else the element's text
    const items = window.MathJax && MathJax.startup && MathJax.startup.document
      ? MathJax.startup.document.getMathItemsWithin(m) : [];
    return (items.length ? items[0].math : m.textContent).trim().slice(0, 80);
  };
  const wide = [...document.querySelectorAll('div.math')].filter(m => m.scrollWidth > m.clientWidth + 1).map(tex_of);
  const images = [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.src);
  return {math: math.length, raw, errors, images, tex, tables, wide, mathjax: !!(window.MathJax && MathJax.version)};
}"""


def look(site: pathlib.Path, out: pathlib.Path, chromium: str, mathjax: pathlib.Path | None) -> list[str]:
    """Open the pages of PAGES in Chromium, check them and take their screenshots."""
    from playwright.sync_api import sync_playwright

    server = serve(site)
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    problems, blocked = [], set()

    def route(route):
        url = route.request.url
        if url.startswith(base):
            return route.continue_()
        if mathjax is not None and url.startswith(CDN):
            file = cdn_file(url, mathjax)
            if file is not None:
                kind = mimetypes.guess_type(file.name)[0] or "application/octet-stream"
                return route.fulfill(status=200, body=file.read_bytes(), headers={"Content-Type": kind})
        blocked.add(url.split("?", 1)[0])
        return route.abort()

    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.set_default_timeout(120_000)  # a busy machine, and the API page is long
            page.route("**/*", route)
            failed = []
            page.on("response", lambda r: r.status >= 400 and failed.append(f"{r.status} {r.url}"))
            page.on("pageerror", lambda e: failed.append(f"JavaScript error: {e}"))
            shown = {path for _, path, _ in PAGES}
            others = [(None, page.relative_to(site).as_posix(), None) for page in sorted(site.rglob("*.html"))]
            for shot, path, selector in PAGES + [other for other in others if other[1] not in shown]:
                failed.clear()
                page.goto(base + path, wait_until="networkidle")
                if path.startswith("search.html?q="):
                    page.wait_for_function(
                        "document.querySelector('#search-results p') !== null"
                        " && !document.querySelector('#search-results').textContent.includes('Searching')")
                    found = page.locator("#search-results ul.search > li").count()
                    print(f"{path}: {found} results")
                    if not found:
                        problems.append(f"{path}: the search found nothing")
                seen = page.evaluate(INSPECT)
                print(f"{path}: {seen['math']} formulas, {len(seen['raw'])} raw, {len(seen['errors'])} MathJax errors,"
                      f" {len(seen['images'])} broken images, {len(seen['tex'])} TeX outside formulas")
                if seen["math"] and not seen["mathjax"]:
                    problems.append(f"{path}: MathJax did not load (no network? pass --mathjax DIR), "
                                    f"{seen['math']} formulas stay raw TeX")
                elif seen["raw"]:
                    problems.append(f"{path}: {len(seen['raw'])} formulas not typeset, e.g. {seen['raw'][:3]}")
                problems += [f"{path}: MathJax error in {e!r}" for e in seen["errors"]]
                problems += [f"{path}: image did not load: {src}" for src in seen["images"]]
                problems += [f"{path}: TeX outside a formula: {text!r}" for text in seen["tex"]]
                problems += [f"{path}: a Markdown table not rendered: {text!r}" for text in seen["tables"]]
                problems += [f"{path}: a formula wider than the page: {text!r}" for text in seen["wide"]]
                problems += [f"{path}: {f}" for f in failed if not f.endswith("/favicon.ico")]
                if shot is None:
                    continue
                if selector is None:
                    page.screenshot(path=out / shot)
                else:
                    page.locator(selector).first.screenshot(  # without furo's floating back-to-top button
                        path=out / shot, style=".back-to-top { display: none !important; }")
                print("wrote", out / shot)
            browser.close()
    finally:
        server.shutdown()
    problems += [f"request leaving the machine blocked: {url}" for url in sorted(blocked)]
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("out", type=pathlib.Path, help="folder for the site (OUT/site) and the screenshots")
    parser.add_argument("--mathjax", type=pathlib.Path, help="node_modules folder with mathjax@4 and its font")
    parser.add_argument("--chromium", default=shutil.which("chromium"), help="the Chromium executable")
    parser.add_argument("--no-build", action="store_true", help="check OUT/site as it is")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    site = out / "site"
    if not args.no_build:
        if site.exists():
            shutil.rmtree(site)
        subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(DOCS), str(site)], check=True)
    problems = check_links(site)
    if args.chromium is None:
        problems.append("no Chromium: apt-get install -y chromium (or pass --chromium PATH)")
    else:
        problems += look(site, out, args.chromium, args.mathjax)
    (out / "problems.txt").write_text("".join(p + "\n" for p in problems))
    print("\n".join(problems) if problems else "every check passed")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
