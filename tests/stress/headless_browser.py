"""Open a local HTML file in headless Chromium and inspect it, with the standard library only.

Chromium is driven over the Chrome DevTools Protocol on ``--remote-debugging-pipe``: it reads
NUL-terminated JSON commands on its file descriptor 3 and writes replies and events on 4. One
page is opened at a fixed viewport, its console errors and uncaught exceptions are collected,
a script is evaluated in it and a PNG screenshot of the viewport is taken.

Chromium comes from Debian's ``chromium`` package (``scripts/setup.sh`` installs it);
:func:`find_chromium` returns None where there is none.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """Path of a Chromium or Chrome executable on ``PATH``, or None."""
    return next((path for name in _CANDIDATES if (path := shutil.which(name))), None)


@dataclass
class PageReport:
    """What the browser saw on one page.

    Attributes
    ----------
    errors : list of str
        Console messages of level error, uncaught exceptions and failed loads, as text.
    value : Any
        The JSON value of the evaluated script.
    screenshot : bytes
        PNG of the first viewport.
    """

    errors: list[str] = field(default_factory=list)
    value: Any = None
    screenshot: bytes = b""


class _Pipe:
    """Commands and events of one Chromium over its debugging pipe."""

    def __init__(self, process: subprocess.Popen, to_browser: int, from_browser: int, *, timeout_s: float):
        self._process, self._out, self._in = process, to_browser, from_browser
        self._buffer, self._next_id, self._timeout_s = b"", 0, timeout_s
        self.events: list[dict] = []

    def _message(self) -> dict:
        while b"\0" not in self._buffer:
            chunk = os.read(self._in, 1 << 16)
            if not chunk:
                raise RuntimeError(f"chromium closed its debugging pipe (exit status {self._process.poll()})")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, *, session: str | None = None) -> dict:
        """Send one command and return its result; events received meanwhile go to ``events``."""
        self._next_id += 1
        command = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            command["sessionId"] = session
        os.write(self._out, json.dumps(command).encode() + b"\0")
        deadline = time.monotonic() + self._timeout_s
        while time.monotonic() < deadline:
            message = self._message()
            if message.get("id") == self._next_id:
                if "error" in message:
                    raise RuntimeError(f"chromium refused {method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)
        raise TimeoutError(f"chromium gave no answer to {method} within {self._timeout_s} s")

    def wait_for(self, event: str) -> None:
        """Read messages until the event ``event`` arrives (or one already did)."""
        deadline = time.monotonic() + self._timeout_s
        while not any(e.get("method") == event for e in self.events):
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {event} from chromium within {self._timeout_s} s")
            self.events.append(self._message())


def _error_texts(events: list[dict]) -> list[str]:
    """Console errors, uncaught exceptions and failed loads among the page's events."""
    out = []
    for e in events:
        params = e.get("params", {})
        if e.get("method") == "Runtime.consoleAPICalled" and params.get("type") == "error":
            out.append(" ".join(str(a.get("value", a.get("description", ""))) for a in params.get("args", [])))
        elif e.get("method") == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            out.append(details.get("exception", {}).get("description") or details.get("text", "exception"))
        elif e.get("method") == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            out.append(params["entry"].get("text", ""))
        elif e.get("method") == "Network.loadingFailed":
            out.append(f"load failed: {params.get('errorText')}")
    return out


def inspect_page(html: Path, script: str, *, width: int, height: int, chromium: str, timeout_s: float = 60.0) -> PageReport:
    """Open ``html`` at a ``width`` x ``height`` px viewport, evaluate ``script`` after load and screenshot.

    Parameters
    ----------
    html : Path
        A local HTML file.
    script : str
        A JavaScript expression; a Promise is awaited. Its value must be JSON-serialisable.
    width, height : int
        Viewport in CSS pixels (device scale factor 1).
    chromium : str
        The browser executable (:func:`find_chromium`).
    timeout_s : float
        Limit of each wait on the browser, seconds.
    """
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    to_browser_r, to_browser_w = os.pipe()
    from_browser_r, from_browser_w = os.pipe()

    def _fds_3_and_4():  # in the child: the protocol's fixed descriptors, inheritable
        for source, target in ((to_browser_r, 3), (from_browser_w, 4)):
            if source == target:
                os.set_inheritable(target, True)  # dup2 onto itself would keep close-on-exec
            else:
                os.dup2(source, target)

    process = subprocess.Popen(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
         "--remote-debugging-pipe", f"--window-size={width},{height}", f"--user-data-dir={profile}", "about:blank"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        preexec_fn=_fds_3_and_4, close_fds=False)
    os.close(to_browser_r)
    os.close(from_browser_w)
    pipe = _Pipe(process, to_browser_w, from_browser_r, timeout_s=timeout_s)
    try:
        target = pipe.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = pipe.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            pipe.send(f"{domain}.enable", session=session)
        pipe.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session=session)
        pipe.events.clear()
        pipe.send("Page.navigate", {"url": html.resolve().as_uri()}, session=session)
        pipe.wait_for("Page.loadEventFired")
        result = pipe.send("Runtime.evaluate", {"expression": script, "awaitPromise": True, "returnByValue": True},
                           session=session)
        if "exceptionDetails" in result:
            raise RuntimeError(f"the inspection script failed: {result['exceptionDetails']}")
        shot = pipe.send("Page.captureScreenshot", {"format": "png"}, session=session)
        return PageReport(errors=_error_texts(pipe.events), value=result["result"].get("value"),
                          screenshot=base64.b64decode(shot["data"]))
    finally:
        try:
            pipe.send("Browser.close")
        except (OSError, RuntimeError, TimeoutError):
            pass
        os.close(to_browser_w)
        os.close(from_browser_r)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        shutil.rmtree(profile, ignore_errors=True)
