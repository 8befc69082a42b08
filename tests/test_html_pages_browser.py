"""Issue 17: the HTML thesis report and the sweep page in a real headless browser.

Chromium (Debian's package; ``scripts/bootstrap`` installs it when missing) loads each page
from a localhost ``http.server``, driven over the Chrome DevTools Protocol with a plain
WebSocket client (``websockets``, the library of the live-view tests). Checked: the page
loads, every ``<img>`` has loaded (``complete`` and ``naturalWidth > 0``), and nothing was
reported as an error: no console error (``console.error``, failed resource loads such as a
missing figure) and no uncaught exception.

The report is built from the synthetic runs of ``tests/test_thesis_report.py`` (the same
writers), the sweep page from a small ``results.jsonl`` with two axes (figures and a success
map).
"""
from __future__ import annotations

import contextlib
import functools
import http.server
import json
import re
import shutil
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"

pytestmark = [
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="chromium is not installed (scripts/bootstrap installs it)"),
    pytest.mark.filterwarnings("ignore:connect\\(\\) must be used:DeprecationWarning"),
]


@contextlib.contextmanager
def _http_server(root: Path) -> Iterator[str]:
    """Serve ``root`` on 127.0.0.1 (any free port) in a thread; yields the base URL."""
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base class's name
        pass


class _Browser:
    """Headless Chromium with one page, driven over CDP (flattened session)."""

    def __init__(self, profile: Path) -> None:
        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
             "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--remote-debugging-port=0",
             "--remote-debugging-address=127.0.0.1", f"--user-data-dir={profile}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        url = None
        deadline = time.monotonic() + 60
        assert self.proc.stderr is not None
        while url is None and time.monotonic() < deadline:
            line = self.proc.stderr.readline()
            if not line and self.proc.poll() is not None:
                break
            m = re.search(r"DevTools listening on (ws://\S+)", line)
            if m:
                url = m.group(1)
        if url is None:
            self.close()
            raise RuntimeError("chromium did not start its DevTools endpoint")
        threading.Thread(target=self.proc.stderr.read, daemon=True).start()  # keep the pipe drained
        from websockets.sync.client import connect

        self.ws = connect(url, max_size=None, open_timeout=30)
        self._id = 0
        self.events: list[dict[str, Any]] = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=True)

    def call(self, method: str, params: dict[str, Any] | None = None, *, session: bool = False,
             timeout: float = 60.0) -> dict[str, Any]:
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = self.session
        self.ws.send(json.dumps(msg))
        deadline = time.monotonic() + timeout
        while True:
            reply = json.loads(self.ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str, timeout: float = 60.0) -> dict[str, Any]:
        for e in self.events:
            if e.get("method") == method:
                return e
        deadline = time.monotonic() + timeout
        while True:
            e = json.loads(self.ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
            self.events.append(e)
            if e.get("method") == method:
                return e

    def load(self, url: str) -> dict[str, Any]:
        """Open ``url``; returns what the page showed: images, title, errors."""
        self.events.clear()
        nav = self.call("Page.navigate", {"url": url}, session=True)
        assert not nav.get("errorText"), nav
        self.wait_event("Page.loadEventFired")
        time.sleep(0.5)  # late console messages
        self.call("Runtime.evaluate", {"expression": "1"}, session=True)  # flush pending events
        expr = ("JSON.stringify({title: document.title, h1: document.querySelectorAll('h1').length, "
                "images: Array.from(document.images).map(i => ({src: i.getAttribute('src'), complete: i.complete, "
                "width: i.naturalWidth, height: i.naturalHeight}))})")
        result = self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True}, session=True)
        page = json.loads(result["result"]["value"])
        errors = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                errors.append(f"exception: {p['exceptionDetails'].get('text')}")
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                errors.append(f"console.{p['type']}: {[a.get('value') for a in p.get('args', [])]}")
            elif m == "Log.entryAdded" and p["entry"].get("level") == "error" \
                    and not p["entry"].get("url", "").endswith("/favicon.ico"):  # the browser's own request
                errors.append(f"log: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        page["errors"] = errors
        return page

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.ws.close()
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_Browser]:
    b = _Browser(tmp_path_factory.mktemp("chromium-profile"))
    try:
        yield b
    finally:
        b.close()


def _check(page: dict[str, Any], min_images: int) -> None:
    assert page["h1"] >= 1, page
    assert len(page["images"]) >= min_images, page["images"]
    broken = [i for i in page["images"] if not i["complete"] or i["width"] <= 0]
    assert not broken, broken
    assert not page["errors"], page["errors"]


@pytest.mark.slow
def test_thesis_report_loads_in_chromium(browser: _Browser, tmp_path: Path) -> None:
    from test_thesis_report import _records, write_synthetic_runs

    import artveh_bringup.report as tr

    root = tmp_path / "runs"
    root.mkdir()
    write_synthetic_runs(root)
    report = tr.build_report(_records(root), tmp_path / "report", wall_time_s=1.0, jobs=1)
    n_figures = len(re.findall(r"<img ", report.index_html.read_text()))
    assert n_figures >= 5
    with _http_server(tmp_path / "report") as base:
        page = browser.load(f"{base}/index.html")
    assert len(page["images"]) == n_figures
    _check(page, n_figures)


def test_sweep_page_loads_in_chromium(browser: _Browser, tmp_path: Path) -> None:
    from artveh_bringup.sweep_results import write_outputs

    rows = []
    for i, speed in enumerate((1.0, 2.0, 3.0)):
        for j, slip in enumerate((0.0, 0.05)):
            rows.append({"task": f"t{i}{j}", "axis.speed": str(speed), "index.speed": i, "value.speed": speed,
                         "axis.slip": str(slip), "index.slip": j, "value.slip": slip, "status": "ok",
                         "success": (i + j) % 2 == 0, "m_ed_rms_m": 0.1 * (i + 1) + j, "m_eh_rms_rad": 0.01 * (i + j)})
    rows.append({"task": "bad", "axis.speed": "3.0", "index.speed": 2, "value.speed": 3.0, "axis.slip": "0.05",
                 "index.slip": 1, "value.slip": 0.05, "status": "failed", "success": False, "error": "boom <&>"})
    (tmp_path / "results.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    write_outputs(tmp_path, "browser <test>")
    n_figures = len(re.findall(r"<img ", (tmp_path / "index.html").read_text()))
    assert n_figures >= 3  # per-axis figures and the success map
    with _http_server(tmp_path) as base:
        page = browser.load(f"{base}/index.html")
    assert page["title"] == "browser <test>"
    _check(page, n_figures)


def test_a_missing_figure_is_caught(browser: _Browser, tmp_path: Path) -> None:
    """The check can fail: a page with a broken image and a console error is reported as such."""
    (tmp_path / "index.html").write_text("<html><head><title>x</title></head><body><h1>x</h1>"
                                         "<img src='figures/missing.png'><script>console.error('bad')</script>"
                                         "</body></html>")
    with _http_server(tmp_path) as base:
        page = browser.load(f"{base}/index.html")
    assert [i["width"] for i in page["images"]] == [0]
    assert any("bad" in e for e in page["errors"]) and any("404" in e or "Failed" in e for e in page["errors"])
