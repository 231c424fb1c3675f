"""Open a report in headless Chromium and check it the way a reader's browser would.

``python -m repro.app.report.browser outputs/reports/paper_tables/index.html [--screenshot shot.png]``

Chromium is driven through the DevTools protocol over a pipe (``--remote-debugging-pipe``:
JSON messages separated by NUL bytes on file descriptors 3 and 4), so no port is opened and no
package beyond the standard library is needed. The check loads the page from disk and records:

* console errors, uncaught exceptions and browser log errors (a Content-Security-Policy
  violation -- the report forbids any network access -- is one);
* failed requests and every request to something other than ``file:`` or ``data:`` (network);
* images that did not decode;
* a screenshot of the first screen, judged blank when nearly every pixel has one colour.
"""
from __future__ import annotations

import io
import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["BrowserCheck", "find_chromium", "check_page", "CHROMIUM_FLAGS", "is_blank"]

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-default-apps", "--disable-extensions", "--mute-audio", "--hide-scrollbars",
)
_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """Path of a Chromium-family browser (``REPRO_CHROMIUM`` overrides), or None."""
    env = os.environ.get("REPRO_CHROMIUM")
    if env:
        return env if Path(env).is_file() else shutil.which(env)
    for name in _NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class BrowserCheck:
    """What the browser saw while loading a page."""

    url: str
    console_errors: list[str] = field(default_factory=list)
    failed_requests: list[str] = field(default_factory=list)
    network_requests: list[str] = field(default_factory=list)
    images: list[dict] = field(default_factory=list)
    title: str = ""
    headings: list[str] = field(default_factory=list)
    screenshot: bytes = b""
    boxes: dict = field(default_factory=dict)
    """Per CSS selector asked for: the first matching element's bounding box in the first screen
    (``top``, ``bottom``, ``left``, ``right``, ``width``, ``height`` in CSS pixels), or None."""
    scroll_width: int = 0
    """The page's scroll width: above the window's width, the page scrolls sideways."""
    _urls: dict = field(default_factory=dict, repr=False)

    @property
    def broken_images(self) -> list[dict]:
        return [i for i in self.images if not i["complete"] or i["width"] == 0]

    @property
    def problems(self) -> list[str]:
        out = [f"console: {m}" for m in self.console_errors]
        out += [f"failed request: {m}" for m in self.failed_requests]
        out += [f"network request: {m}" for m in self.network_requests]
        out += [f"image did not load: {i['alt'] or i['src'][:60]}" for i in self.broken_images]
        if not self.screenshot:
            out.append("no screenshot")
        elif is_blank(self.screenshot):
            out.append("the first screen is blank")
        return out


def is_blank(png: bytes, *, min_ink: float = 0.01) -> bool:
    """True if less than ``min_ink`` of the pixels differ from the most common colour."""
    from PIL import Image

    image = Image.open(io.BytesIO(png)).convert("L")
    hist = image.histogram()
    total = sum(hist)
    return (total - max(hist)) / total < min_ink


class _Pipe:
    """DevTools protocol client over Chromium's debugging pipe."""

    def __init__(self, proc: subprocess.Popen, to_browser: int, from_browser: int):
        self.proc = proc
        self.out = os.fdopen(to_browser, "wb", buffering=0)
        self.inp = os.fdopen(from_browser, "rb", buffering=0)
        self.next_id = 0
        self.responses: dict[int, dict] = {}
        self.events: "queue.Queue[dict]" = queue.Queue()
        self.cond = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        buf = b""
        while True:
            chunk = self.inp.read(65536)
            if not chunk:
                break
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    with self.cond:
                        self.responses[msg["id"]] = msg
                        self.cond.notify_all()
                else:
                    self.events.put(msg)
        with self.cond:
            self.cond.notify_all()

    def send(self, method: str, params: dict | None = None, session: str | None = None, timeout: float = 30) -> dict:
        self.next_id += 1
        mid = self.next_id
        msg = {"id": mid, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        self.out.write(json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        with self.cond:
            while mid not in self.responses:
                left = deadline - time.monotonic()
                if left <= 0 or (not self.reader.is_alive()):
                    raise RuntimeError(f"chromium did not answer {method} within {timeout} s")
                self.cond.wait(left)
        reply = self.responses.pop(mid)
        if "error" in reply:
            raise RuntimeError(f"chromium: {method} failed: {reply['error']}")
        return reply.get("result", {})


def _collect(event: dict, check: BrowserCheck) -> str | None:
    method, p = event.get("method"), event.get("params", {})
    if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
        check.console_errors.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
    elif method == "Runtime.exceptionThrown":
        d = p.get("exceptionDetails", {})
        check.console_errors.append(d.get("exception", {}).get("description") or d.get("text", "exception"))
    elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
        e = p["entry"]
        check.console_errors.append(f"{e.get('source')}: {e.get('text')} {e.get('url', '')}".strip())
    elif method == "Network.loadingFailed":
        url = check._urls.get(p.get("requestId"), p.get("requestId"))
        why = p.get("blockedReason") or p.get("errorText") or "failed"
        check.failed_requests.append(f"{why}: {url}")
    elif method == "Network.requestWillBeSent":
        url = p.get("request", {}).get("url", "")
        check._urls[p.get("requestId")] = url[:120]
        if not url.startswith(("file:", "data:", "about:")):
            check.network_requests.append(url)
    elif method == "Network.responseReceived":
        status = p.get("response", {}).get("status", 200)
        if status >= 400:
            check.failed_requests.append(f"HTTP {status} {p['response'].get('url')}")
    return method


_PROBE = """JSON.stringify({
  title: document.title,
  scrollWidth: document.documentElement.scrollWidth,
  boxes: Object.fromEntries(SELECTORS.map(s => {
    const e = document.querySelector(s);
    if (!e) return [s, null];
    const r = e.getBoundingClientRect();
    return [s, {top: r.top, bottom: r.bottom, left: r.left, right: r.right, width: r.width, height: r.height}];
  })),
  headings: [...document.querySelectorAll('h2')].map(h => h.textContent.trim()),
  images: [...document.images].map(i => ({src: i.src.slice(0, 40), alt: i.alt, complete: i.complete,
                                          width: i.naturalWidth, height: i.naturalHeight}))
})"""


def _high(*fds: int) -> tuple[int, ...]:
    """Move fds above 9 (close-on-exec), so the child's dup2 onto 3 and 4 never hits its source."""
    import fcntl

    out = []
    for fd in fds:
        out.append(fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10))
        os.close(fd)
    return tuple(out)


def check_page(path: str | Path, *, chromium: str | None = None, width: int = 1280, height: int = 900,
               timeout: float = 60, settle: float = 0.5, boxes: tuple[str, ...] = ()) -> BrowserCheck:
    """Load ``path`` (an HTML file) in headless Chromium; see the module docstring. ``boxes``:
    CSS selectors whose first element's bounding box to measure (:attr:`BrowserCheck.boxes`)."""
    exe = chromium or find_chromium()
    if exe is None:
        raise FileNotFoundError("no Chromium found (install Debian's `chromium`, or set REPRO_CHROMIUM)")
    url = Path(path).resolve().as_uri()
    check = BrowserCheck(url)
    with tempfile.TemporaryDirectory(prefix="repro-chromium-") as profile:
        to_r, to_w = _high(*os.pipe())  # browser reads commands on fd 3
        from_r, from_w = _high(*os.pipe())  # and writes replies on fd 4

        def fds():
            # In the child only: put the pipe ends where Chromium expects them. os.pipe() fds
            # are close-on-exec, so nothing else of ours leaks; dup2 makes 3 and 4 inheritable.
            os.dup2(to_r, 3)
            os.dup2(from_w, 4)

        cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-pipe",
               f"--window-size={width},{height}", "about:blank"]
        proc = subprocess.Popen(cmd, preexec_fn=fds, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                close_fds=False)
        os.close(to_r)
        os.close(from_w)
        cdp = _Pipe(proc, to_w, from_r)
        try:
            target = cdp.send("Target.createTarget", {"url": "about:blank"}, timeout=timeout)["targetId"]
            session = cdp.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            for domain in ("Runtime", "Log", "Network", "Page"):
                cdp.send(f"{domain}.enable", session=session)
            cdp.send("Emulation.setDeviceMetricsOverride",
                     {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session=session)
            cdp.send("Page.navigate", {"url": url}, session=session)
            deadline = time.monotonic() + timeout
            loaded_at = None
            while True:
                now = time.monotonic()
                if now > deadline:
                    raise RuntimeError(f"{url} did not finish loading within {timeout} s")
                if loaded_at is not None and now - loaded_at > settle:
                    break
                try:
                    event = cdp.events.get(timeout=0.1)
                except queue.Empty:
                    continue
                if event.get("sessionId") not in (None, session):
                    continue
                if _collect(event, check) == "Page.loadEventFired":
                    loaded_at = time.monotonic()
            expression = f"(() => {{ const SELECTORS = {json.dumps(list(boxes))};\nreturn {_PROBE}; }})()"
            probe = cdp.send("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session=session)
            info = json.loads(probe["result"]["value"])
            check.title, check.headings, check.images = info["title"], info["headings"], info["images"]
            check.boxes, check.scroll_width = info["boxes"], int(info["scrollWidth"])
            shot = cdp.send("Page.captureScreenshot", {"format": "png"}, session=session)
            import base64

            check.screenshot = base64.b64decode(shot["data"])
            while not cdp.events.empty():  # late events
                _collect(cdp.events.get_nowait(), check)
            try:
                cdp.send("Browser.close", timeout=5)
            except RuntimeError:
                pass
        finally:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            for f in (cdp.out, cdp.inp):
                try:
                    f.close()
                except OSError:
                    pass
    return check


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m repro.app.report.browser", description=__doc__.splitlines()[0])
    parser.add_argument("html", help="the report's index.html")
    parser.add_argument("--screenshot", help="write the first screen to this PNG file")
    args = parser.parse_args(argv)
    try:
        check = check_page(args.html)
    except (FileNotFoundError, RuntimeError) as exc:
        print(f"browser check: error: {exc}", file=sys.stderr)
        return 2
    if args.screenshot:
        Path(args.screenshot).write_bytes(check.screenshot)
    print(f"{check.url}: {len(check.images)} image(s), sections: {', '.join(check.headings)}")
    for problem in check.problems:
        print(f"  problem: {problem}")
    print("browser check: " + ("OK" if not check.problems else f"{len(check.problems)} problem(s)"))
    return 0 if not check.problems else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
