"""The report of `lumos validate` (docs/validation.md): valid HTML by a conforming parser, and a
page headless Chromium opens with no console errors, every plot and image drawn."""

import subprocess

import html5lib
import pytest

from conftest import ROOT, cli_path


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    r = subprocess.run([cli_path(), "validate", "--quick", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out / "index.html"


def test_the_report_is_valid_html(report):
    # html5lib in strict mode raises on any parse error of the HTML5 specification's algorithm.
    doc = html5lib.HTMLParser(strict=True, namespaceHTMLElements=False).parse(report.read_bytes())
    sections = doc.findall(".//section")
    assert len(sections) >= 18
    # Inline SVG is parsed into the SVG namespace.
    assert all(s.find(".//{http://www.w3.org/2000/svg}svg") is not None for s in sections), "a plot per case"
    assert doc.find(".//title").text == "lumos validation"


def test_the_report_opens_in_chromium_without_errors(report, browser):
    context = browser.new_context(viewport={"width": 1100, "height": 1500})
    page = context.new_page()
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(report.as_uri())
    # Every image decoded (data URLs), every plot laid out.
    assert page.evaluate("() => [...document.images].every(i => i.complete && i.naturalWidth > 0)")
    assert page.evaluate("() => [...document.querySelectorAll('svg')].every(s => s.getBoundingClientRect().width > 100)")
    assert page.locator("td.fail").count() == 0
    shots = ROOT / "target" / "validation-screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shots / "validation.png"))
    context.close()
    assert not errors, errors
