"""Screenshot a recording as a user sees it in Rerun's web viewer, without a display.

A developer tool, not part of `make test`. It serves the viewer app with `rerun --serve-web`,
serves the .rrd over HTTP beside it, opens both in Debian's headless Chromium driven by
Playwright (`pip install -e '.[viewer]'`, `apt-get install chromium`; no browser download),
and saves one PNG per requested moment: it types the sim time (s; the blueprint's timeline) into
the time panel's time box (the viewer's `#when=` URL fragment does not move the cursor of a
recording opened from a file). It prints how long the viewer took to load the recording: until
its window stops changing (it opens paused), to within one poll:

    python scripts/view_recording.py runs/demo.rrd --at 0.5 --at 2.9 --out docs/demo
"""

from __future__ import annotations

import argparse
import base64
import functools
import http.server
import shutil
import subprocess
import sys
import threading
import time
import urllib.parse
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"  # Debian's package: `apt-get install chromium`
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",  # the viewer falls back to WebGL on SwiftShader
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWER_PORT, FILE_PORT = 9190, 9191
LOAD_WAIT_S = 600.0  # s at most for the wasm viewer to load a recording
POLL_S = 5.0  # s between looks at the window while it loads
STILL_POLLS = 3  # identical looks in a row: loaded
SETTLE_S = 15.0  # after moving the time cursor, for the software rasteriser to draw
TIME_BOX = (45, 14)  # px from the window's bottom-right corner: the collapsed time panel's box


class _CorsFiles(http.server.SimpleHTTPRequestHandler):
    """Static files the viewer (on another port) may fetch."""

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, *args: object) -> None:
        pass


def screenshots(
    rrd: Path,
    moments: list[float],
    out: Path,
    size: tuple[int, int],
    load_wait: float = LOAD_WAIT_S,
) -> list[Path]:
    """One PNG per moment (s of sim time), `<out>_<moment>s.png`."""
    handler = functools.partial(_CorsFiles, directory=str(rrd.parent.resolve()))
    files = http.server.ThreadingHTTPServer(("127.0.0.1", FILE_PORT), handler)
    threading.Thread(target=files.serve_forever, daemon=True).start()
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or "rerun"
    viewer = subprocess.Popen(
        [rerun, "--serve-web", "--web-viewer-port", str(VIEWER_PORT)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    shots = []
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            data = f"http://127.0.0.1:{FILE_PORT}/{rrd.name}"
            page.goto(f"http://127.0.0.1:{VIEWER_PORT}/?url={urllib.parse.quote(data, safe='')}")
            # Playwright's own screenshot waits for an idle page; the viewer never idles
            cdp = page.context.new_cdp_session(page)
            print(f"loaded in {_wait_until_still(cdp, load_wait):.0f} s", file=sys.stderr)
            for moment in moments:
                page.mouse.dblclick(size[0] - TIME_BOX[0], size[1] - TIME_BOX[1])
                page.keyboard.press("Control+A")
                page.keyboard.type(f"{moment:g}s")
                page.keyboard.press("Enter")
                time.sleep(SETTLE_S)
                png = cdp.send("Page.captureScreenshot", {"format": "png"})["data"]
                path = out.parent / f"{out.name}_{moment:g}s.png"
                path.write_bytes(base64.b64decode(png))
                shots.append(path)
            browser.close()
    finally:
        viewer.terminate()
        viewer.wait()
        files.shutdown()
    return shots


def _wait_until_still(cdp, limit: float) -> float:
    """Seconds until STILL_POLLS looks in a row show the same window (the recording loaded, the
    viewer paused at its start), less the still polls themselves; `limit` if it never is."""
    started, looks = time.monotonic(), []
    while time.monotonic() - started < limit:
        time.sleep(POLL_S)
        looks = [*looks[-(STILL_POLLS - 1) :], cdp.send("Page.captureScreenshot")["data"]]
        if len(looks) == STILL_POLLS and len(set(looks)) == 1:
            return time.monotonic() - started - (STILL_POLLS - 1) * POLL_S
    return limit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rrd", type=Path)
    parser.add_argument("--at", type=float, action="append", required=True, help="sim time, s")
    parser.add_argument("--out", type=Path, required=True, help="PNG path prefix")
    parser.add_argument("--size", default="1600x1000", help="viewport, WxH")
    parser.add_argument("--wait", type=float, default=LOAD_WAIT_S, help="s at most to let it load")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    for path in screenshots(args.rrd, args.at, args.out, (width, height), args.wait):
        print(path)


if __name__ == "__main__":
    main()
