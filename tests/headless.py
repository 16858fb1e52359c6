"""Headless Chromium driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`): no
port, no network, no client library. Used by tests/test_reports.py and docs/screenshots.py.

Chromium reads commands on its fd 3 and writes replies and events on its fd 4, one JSON message
each, ended by a NUL byte. One browser serves many pages (a new target each), so a test pays the
browser's start-up once.

Start-up stays a second or two because nothing is fetched: the flags switch off every background
connection (component updates, sync, safe browsing, metrics, DNS prefetch) that a closed network
would otherwise refuse or leave hanging, and the profile is a fresh empty folder.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--no-default-browser-check",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-default-apps", "--disable-extensions", "--disable-domain-reliability", "--metrics-recording-only",
         "--disable-features=Translate,OptimizationHints,MediaRouter,DialMediaRouteProvider,AutofillServerCommunication",
         "--dns-prefetch-disable", "--safebrowsing-disable-auto-update", "--password-store=basic",
         "--use-mock-keychain", "--hide-scrollbars", "--mute-audio"]


class DevToolsError(RuntimeError):
    pass


class Browser:
    """`with Browser(exe, profile) as b: page = b.open(url)`; every page's console errors and uncaught
    exceptions are collected in `page.errors`."""

    def __init__(self, executable: str, profile: Path, timeout_s: float = 60.0):
        self.timeout_s = timeout_s
        to_chrome_r, to_chrome_w = os.pipe()
        from_chrome_r, from_chrome_w = os.pipe()
        # high, close-on-exec copies, so that the child's dup2 onto 3 and 4 cannot clobber them
        hi = [fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in (to_chrome_r, from_chrome_w)]
        for fd in (to_chrome_r, from_chrome_w):
            os.close(fd)

        def onto_3_and_4():
            os.dup2(hi[0], 3)
            os.dup2(hi[1], 4)

        self.log = profile.with_suffix(".log")
        profile.mkdir(parents=True, exist_ok=True)
        with self.log.open("wb") as err:
            self.proc = subprocess.Popen(
                [executable, *FLAGS, "--remote-debugging-pipe", f"--user-data-dir={profile}", "about:blank"],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, close_fds=False,
                preexec_fn=onto_3_and_4, start_new_session=True)
        for fd in hi:
            os.close(fd)
        self._w, self._r = to_chrome_w, from_chrome_r
        self._buf = b""
        self._next_id = 0
        self.events: list[dict] = []

    # -- the wire -----------------------------------------------------------------------------
    def _send(self, method: str, params: dict | None = None, session: str | None = None) -> int:
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        return self._next_id

    def _read(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._r], [], [], left)[0]:
                raise DevToolsError(f"no answer from Chromium within {self.timeout_s} s; its log: {self.log}")
            chunk = os.read(self._r, 1 << 16)
            if not chunk:
                raise DevToolsError(f"Chromium closed the pipe (exit code {self.proc.poll()}); its log: {self.log}")
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        sent = self._send(method, params, session)
        deadline = time.monotonic() + self.timeout_s
        while True:
            msg = self._read(deadline)
            if msg.get("id") == sent:
                if "error" in msg:
                    raise DevToolsError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_for(self, method: str, session: str) -> dict:
        deadline = time.monotonic() + self.timeout_s
        for i, e in enumerate(self.events):
            if e.get("method") == method and e.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            msg = self._read(deadline)
            if msg.get("method") == method and msg.get("sessionId") == session:
                return msg
            self.events.append(msg)

    # -- pages --------------------------------------------------------------------------------
    def open(self, url: str, width: int = 1200, height: int = 900) -> "Page":
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, target, session)
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=session)
        page.resize(width, height)
        self.call("Page.navigate", {"url": url}, session=session)
        self.wait_for("Page.loadEventFired", session)
        page.evaluate("new Promise(r => setTimeout(r, 200))", await_promise=True)  # timers queued at load ran
        return page

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.call("Browser.close")
                self.proc.wait(timeout=10)
            except (DevToolsError, OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(timeout=10)
        for fd in (self._w, self._r):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Page:
    def __init__(self, browser: Browser, target: str, session: str):
        self.browser, self.target, self.session = browser, target, session

    def evaluate(self, expression: str, await_promise: bool = False):
        r = self.browser.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                   "awaitPromise": await_promise}, session=self.session)
        if "exceptionDetails" in r:
            raise DevToolsError(f"{expression[:60]}...: {r['exceptionDetails']}")
        return r["result"].get("value")

    def resize(self, width: int, height: int) -> None:
        self.browser.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                                                                 "deviceScaleFactor": 1, "mobile": False},
                          session=self.session)

    @property
    def errors(self) -> list[str]:
        """Uncaught exceptions, console.error/assert calls and error log entries of this page."""
        out = []
        for e in self.browser.events:
            if e.get("sessionId") != self.session:
                continue
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                d = p["exceptionDetails"]
                out.append(f"uncaught: {d.get('exception', {}).get('description') or d.get('text')}")
            elif e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console." + p["type"] + ": " + " ".join(str(a.get("value", a.get("description")))
                                                                      for a in p.get("args", [])))
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                out.append(f"log: {p['entry']['text']} ({p['entry'].get('url', '')})")
        return out

    def screenshot(self, path: Path, top: float = 0.0, height: float | None = None, width: int = 1200) -> Path:
        """A PNG of the page from `top` (CSS px) down `height` px, or to its end."""
        full = self.evaluate("document.documentElement.scrollHeight")
        height = min(height or full, full - top)
        self.resize(width, int(top + height))
        shot = self.browser.call("Page.captureScreenshot", {
            "format": "png", "captureBeyondViewport": True,
            "clip": {"x": 0, "y": top, "width": width, "height": height, "scale": 1}}, session=self.session)
        path.write_bytes(base64.b64decode(shot["data"]))
        return path

    def close(self) -> None:
        self.browser.call("Target.closeTarget", {"targetId": self.target})


def find_chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")
