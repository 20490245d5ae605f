"""report.html as a reader sees it: headless Chromium at 1400 px (tests/browser.py).

Skipped, with the reason, where no Chromium is installed (`.ci/run` installs
Debian's `chromium` when it can).
"""

import pytest
from browser import Browser, find_chromium

pytestmark = pytest.mark.skipif(
    find_chromium() is None, reason="no Chromium installed (Debian: apt-get install chromium)"
)

#: What raw Markdown left in the visible text would look like.
RAW_MARKDOWN = r"\*\*|`|\]\(|\\[_*`#\[\]]|^#+ |^\|.*\|$"


@pytest.fixture(scope="module")
def page(paper_report):
    folder, _ = paper_report
    with Browser(width=1400, height=900) as browser:
        browser.open(folder / "report.html")
        yield browser


def test_no_horizontal_overflow(page):
    width, inner = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
    assert width <= inner == 1400


def test_no_console_errors_and_no_failed_loads(page):
    assert page.errors == [] and page.failed == []


def test_every_image_is_decoded(page):
    images = page.evaluate("Array.from(document.images).map(i => [i.complete, i.naturalWidth])")
    assert images and all(complete and width > 0 for complete, width in images)


def test_no_raw_markdown_in_the_visible_text(page):
    found = page.evaluate(
        "document.body.innerText.split('\\n').filter(l => new RegExp("
        + repr(RAW_MARKDOWN)
        + ", 'm').test(l))"
    )
    assert found == []


def test_every_table_fits_or_scrolls_in_its_own_box(page):
    """A table wider than the text column scrolls inside its box; none widens the page."""
    boxes = page.evaluate(
        "Array.from(document.querySelectorAll('.scroll')).map(b => [b.getBoundingClientRect()"
        ".right, document.body.getBoundingClientRect().right])"
    )
    assert boxes and all(right <= body + 1 for right, body in boxes)


def test_a_table_of_contents_links_every_section(page):
    links, headings = page.evaluate(
        "[Array.from(document.querySelectorAll('nav.toc a')).map(a => a.getAttribute('href')), "
        "Array.from(document.querySelectorAll('h2')).map(h => '#' + h.id)]"
    )
    assert links == headings and len(headings) >= 6
