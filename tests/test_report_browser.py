"""report.html and index.html in a real browser (headless Chromium, the Debian package):
they load from disk without console messages, every image decodes, and the screenshot's
regions of the input's picture and of the SVG drawings are really drawn (pixel statistics)."""
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ernest.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "baufix" / "scenes"
WIDTH, HEIGHT = 1200, 3000
CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(n)), None)

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed "
                                 "(Debian: apt-get install chromium; .ci/run installs it)")]

#: appended to a copy of a page: lists every image with its box once the page has loaded
PROBE = """<script>
window.addEventListener("load", function () {
  var out = [];
  document.querySelectorAll("img").forEach(function (img) {
    var r = img.getBoundingClientRect();
    out.push({cls: img.className, id: img.id, alt: img.alt, x: r.left + scrollX, y: r.top + scrollY,
              w: r.width, h: r.height, natural: img.naturalWidth, complete: img.complete});
  });
  var pre = document.createElement("pre");
  pre.id = "probe"; pre.style.display = "none"; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def _chromium(tmp_path, *args):
    cmd = [CHROMIUM, "--headless", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
           "--force-device-scale-factor=1", f"--window-size={WIDTH},{HEIGHT}",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--run-all-compositor-stages-before-draw", "--virtual-time-budget=10000", *args]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.insert(1, "--no-sandbox")   # Chromium refuses to run as root with its sandbox
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def _open(tmp_path, page: Path):
    """(images with their boxes, console lines, screenshot as an RGB array) of ``page``."""
    import cv2
    probed = page.with_name(page.stem + ".probe.html")
    probed.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"),
                      encoding="utf-8")
    url = probed.as_uri()
    dom = _chromium(tmp_path, "--dump-dom", url)
    console = [line for line in dom.stderr.splitlines() if ":CONSOLE" in line]
    match = re.search(r'<pre id="probe" style="display: none;">(.*?)</pre>', dom.stdout, re.S)
    assert match, dom.stdout[-2000:] + dom.stderr[-2000:]
    import html
    images = json.loads(html.unescape(match.group(1)))
    shot = tmp_path / (page.stem + ".png")
    done = _chromium(tmp_path, f"--screenshot={shot}", url)
    assert shot.is_file(), done.stderr[-2000:]
    console += [line for line in done.stderr.splitlines() if ":CONSOLE" in line]
    return images, console, cv2.imread(str(shot))[:, :, ::-1]


def _region(pixels, box):
    x0, y0 = int(box["x"]) + 2, int(box["y"]) + 2
    x1, y1 = int(box["x"] + box["w"]) - 2, min(int(box["y"] + box["h"]) - 2, pixels.shape[0])
    assert x1 - x0 > 20 and y1 - y0 > 20, box
    return pixels[y0:y1, x0:x1].astype(float)


def _drawn_graph(region) -> bool:
    """An SVG graph: mostly white paper, with dark strokes and text in it."""
    gray = region.mean(axis=2)
    dark = (gray < 128).mean()
    return 0.002 < dark < 0.5 and gray.std() > 10


def _drawn_picture(region) -> bool:
    """A photo-like picture: many colours, not one flat tone."""
    colours = len(np.unique((region // 8).astype(np.uint8).reshape(-1, 3), axis=0))
    return region.std() > 15 and colours > 100


@pytest.fixture(scope="module")
def batch_out(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("html")
    src = tmp / "in"
    src.mkdir()
    for name in ("fig3-18.png", "figB-6.png"):
        shutil.copy(SCENES / name, src / name)
    (src / "notes.txt").write_text("no image\n")
    out = tmp / "out"
    assert main(["analyze", str(src), "--kb", "baufix", "--out", str(out), "--html",
                 "--jobs", "1"]) == 1
    return out


def test_the_input_report_draws_its_picture_and_svgs(batch_out, tmp_path):
    page = batch_out / "fig3-18.png" / "report.html"
    text = page.read_text()
    assert not re.search(r'(src|href)="(?!data:|#)', text)      # self-contained: inline only
    images, console, pixels = _open(tmp_path, page)
    assert console == []
    assert images and all(i["complete"] and i["natural"] > 0 for i in images), images
    picture = next(i for i in images if i["id"] == "picture")
    assert _drawn_picture(_region(pixels, picture))
    svgs = [i for i in images if "svg" in i["cls"].split()]
    titles = [i["alt"] for i in svgs]
    assert "search tree" in titles and any(t.startswith("mating feature graph") for t in titles)
    visible = [i for i in svgs if i["y"] + 40 < HEIGHT]
    assert visible
    for svg in visible:
        assert _drawn_graph(_region(pixels, svg)), svg["alt"]
    # a blank or flat region is not taken for a drawing (the checks can fail)
    for flat in (255.0, 128.0):
        blank = np.full((200, 300, 3), flat)
        assert not _drawn_graph(blank) and not _drawn_picture(blank)


def test_the_index_draws_thumbnails_and_plots_and_lists_every_input(batch_out, tmp_path):
    page = batch_out / "index.html"
    text = page.read_text()
    assert text.count('<tr class="') == 3 and 'class="error"' in text and "notes.txt" in text
    images, console, pixels = _open(tmp_path, page)
    assert console == []
    assert len(images) == 3 + 2   # status, alpha and seconds plots; two thumbnails
    assert all(i["complete"] and i["natural"] > 0 for i in images)
    for image in images:
        region = _region(pixels, image)
        assert _drawn_picture(region) or _drawn_graph(region), image["alt"]
