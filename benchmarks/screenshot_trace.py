"""A PNG of a trace as rerun's web viewer shows it: `screenshot_trace.py TRACE.rrd OUT.png`.

What a new user sees on opening the trace: rerun's own web viewer (served by `rerun
--serve-web`, on the loopback only) loads the file over HTTP (a small server of this script's,
with the CORS header the viewer's fetch needs) in headless Chromium with its software
rasterizer, driven by playwright with the system's browser (Debian's `chromium` package: no
browser download). The script waits until the viewer has decoded the file and its picture has
stopped changing, then saves the PNG. Not part of `make test` (`make screenshot`).

Needs: `apt-get install chromium` and `pip install playwright` (the `screenshot` extra).
"""

from __future__ import annotations

import argparse
import functools
import socket
import subprocess
import sys
import threading
import time
import urllib.parse
import urllib.request
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
# Chromium without a GPU: WebGL through ANGLE on SwiftShader, the software rasterizer.
BROWSER_ARGS = (
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--no-sandbox",
)
DECODED = "Finished decoding .rrd file"  # the viewer's console line once the file is read
FAILED = "Data source failed"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class CorsHandler(SimpleHTTPRequestHandler):
    """Files of one folder, with the header that lets the viewer (another port) fetch them."""

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, *args) -> None:  # quiet
        pass


def serve_folder(folder: Path) -> tuple[ThreadingHTTPServer, int]:
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(CorsHandler, directory=str(folder)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, server.server_address[1]


def start_viewer(port: int, timeout: float) -> subprocess.Popen:
    """rerun's web viewer on `port` (its gRPC server, unused here, on another free port)."""
    command = [sys.executable, "-m", "rerun", "--serve-web", "--bind", "127.0.0.1"]
    command += ["--web-viewer-port", str(port), "--port", str(free_port())]
    viewer = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2).close()
            return viewer
        except OSError:
            if viewer.poll() is not None:
                raise RuntimeError(f"the rerun web viewer exited ({viewer.returncode})") from None
            time.sleep(0.5)
    viewer.terminate()
    raise TimeoutError(f"the rerun web viewer did not answer on port {port} in {timeout:g} s")


def screenshot(url: str, out: Path, size: tuple[int, int], timeout: float) -> None:
    """Open `url`, wait for the file to be decoded, then until two pictures 3 s apart are the
    same (the software rasterizer draws slowly), and save the last one."""
    from playwright.sync_api import sync_playwright

    lines: list[str] = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=list(BROWSER_ARGS))
        try:
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            page.on("console", lambda message: lines.append(message.text))
            page.goto(url)
            deadline = time.monotonic() + timeout
            while not any(DECODED in line for line in lines):
                if any(FAILED in line for line in lines):
                    raise RuntimeError(next(line for line in lines if FAILED in line))
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the viewer had not loaded the trace after {timeout:g} s")
                page.wait_for_timeout(500)  # lets playwright deliver the console messages
            before = None
            while True:
                page.wait_for_timeout(3000)
                # a loaded machine's software rasterizer can take longer than playwright's 30 s
                remaining_ms = max(30_000.0, (deadline - time.monotonic()) * 1e3)
                picture = page.screenshot(timeout=remaining_ms)
                if picture == before or time.monotonic() > deadline:
                    break
                before = picture
            out.write_bytes(picture)
        finally:
            browser.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trace", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--size", default="1600x900", help="the browser window, WIDTHxHEIGHT (px)")
    parser.add_argument("--timeout", type=float, default=300.0, help="s to wait for the viewer")
    args = parser.parse_args(argv)
    trace = args.trace.resolve()
    if not trace.is_file():
        parser.error(f"{args.trace}: no such file")
    width, height = (int(side) for side in args.size.lower().split("x"))
    server, http_port = serve_folder(trace.parent)
    web_port = free_port()
    viewer = start_viewer(web_port, args.timeout)
    try:
        source = f"http://127.0.0.1:{http_port}/{urllib.parse.quote(trace.name)}"
        url = f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(source, safe='')}"
        args.out.parent.mkdir(parents=True, exist_ok=True)
        screenshot(url, args.out, (width, height), args.timeout)
    finally:
        viewer.terminate()
        viewer.wait(timeout=10)
        server.shutdown()
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
