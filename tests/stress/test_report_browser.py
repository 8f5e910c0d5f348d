"""The stress report as a person sees it: opened in headless Chromium at 1400 x 900 px.

No console errors, every embedded image decodes, and the headline table and the main plot are
in the first viewport. The screenshot of that viewport is kept as an artifact:
``<pytest basetemp>/report-browser/first_screen.png`` (pass ``--basetemp DIR`` to choose where;
the path is printed, shown with ``-s``). Skipped, with the reason, where no Chromium is installed.
"""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from binsim.report.study_report import HEADLINE_TABLE_ID, MAIN_PLOT_ID

from .headless_browser import find_chromium, inspect_page

WIDTH, HEIGHT = 1400, 900
#: Evaluated in the page after load: each image decoded (or not), the viewport, the page's
#: width and the boxes (CSS px, viewport coordinates) of the headline table and the main plot's image.
PAGE_FACTS = f"""
(async () => {{
  const box = (element) => {{
    if (!element) return null;
    const r = element.getBoundingClientRect();
    return {{top: r.top, bottom: r.bottom, left: r.left, right: r.right}};
  }};
  const images = await Promise.all([...document.images].map(image =>
    image.decode().then(() => ({{decoded: true, width: image.naturalWidth}}),
                        () => ({{decoded: false, width: image.naturalWidth}}))));
  return {{
    images,
    viewport: [window.innerWidth, window.innerHeight],
    scroll_width: document.documentElement.scrollWidth,
    boxes: {{"{HEADLINE_TABLE_ID}": box(document.getElementById("{HEADLINE_TABLE_ID}")),
             "{MAIN_PLOT_ID}": box(document.querySelector("#{MAIN_PLOT_ID} img"))}},
  }};
}})()
"""


@pytest.fixture(scope="module")
def chromium():
    path = find_chromium()
    if path is None:
        pytest.skip("no Chromium on PATH (chromium, chromium-browser, google-chrome): the report's browser checks need "
                    "Debian's chromium package (scripts/setup.sh installs it when run as root)")
    return path


def test_report_first_screen_in_a_real_browser(tiny_run, chromium, tmp_path_factory):
    report = inspect_page(tiny_run / "report.html", PAGE_FACTS, width=WIDTH, height=HEIGHT, chromium=chromium)
    artifact = tmp_path_factory.getbasetemp() / "report-browser" / "first_screen.png"
    artifact.parent.mkdir(exist_ok=True)
    artifact.write_bytes(report.screenshot)
    print(f"screenshot of the report's first screen: {artifact}")

    assert report.errors == []
    facts = report.value
    pngs = sorted((tiny_run / "plots").glob("*.png")) + sorted((tiny_run / "qualitative").glob("*.png"))
    assert len(facts["images"]) == len(pngs)
    assert all(image["decoded"] and image["width"] >= 100 for image in facts["images"]), facts["images"]
    assert facts["viewport"] == [WIDTH, HEIGHT] and facts["scroll_width"] <= WIDTH  # no sideways scrolling
    for element in (HEADLINE_TABLE_ID, MAIN_PLOT_ID):
        box = facts["boxes"][element]
        assert box is not None, element
        assert 0 <= box["top"] < box["bottom"] <= HEIGHT and 0 <= box["left"] < box["right"] <= WIDTH, (element, box)
    shot = cv2.imdecode(np.frombuffer(report.screenshot, np.uint8), cv2.IMREAD_COLOR)
    assert shot.shape[:2] == (HEIGHT, WIDTH) and shot.std() > 10  # a drawn page, not a blank one


def test_the_browser_check_sees_a_broken_image_and_a_console_error(chromium, tmp_path):
    page = tmp_path / "broken.html"
    page.write_text(f"<!DOCTYPE html><html><body><table id='{HEADLINE_TABLE_ID}'><tr><td>x</td></tr></table>"
                    "<img src='data:image/png;base64,iVBORw0KGgo='><script>console.error('drawn wrong')</script>"
                    "</body></html>")
    report = inspect_page(page, PAGE_FACTS, width=WIDTH, height=HEIGHT, chromium=chromium)
    assert report.errors == ["drawn wrong"]
    assert report.value["images"] == [{"decoded": False, "width": 0}]
    assert report.value["boxes"][MAIN_PLOT_ID] is None and report.value["boxes"][HEADLINE_TABLE_ID]["top"] > 0


def test_find_chromium_is_none_without_a_browser_on_path(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert find_chromium() is None
