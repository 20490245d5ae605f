"""Headless Chromium driven over the DevTools protocol, standard library only.

``chromium --headless --remote-debugging-pipe`` reads protocol commands on its
file descriptor 3 and writes replies and events on 4, each a JSON message
ended by a NUL byte. `Browser` opens a page in a tab of a given width, waits
for its load event, collects console errors, exceptions and failed loads,
evaluates JavaScript and takes screenshots: enough for tests/test_browser.py
and for the screenshots in docs/.

    python tests/browser.py report/report.html docs/report_top.png [--y 0] [--height 900]
"""

import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: Where Debian's package puts it (`.ci/run` installs it when it can).
CANDIDATES = ("chromium", "chromium-browser", "google-chrome")


def find_chromium():
    """The Chromium executable, or None."""
    return next((path for path in map(shutil.which, CANDIDATES) if path), None)


class Browser:
    """One headless Chromium, one tab; use as a context manager."""

    def __init__(self, executable=None, width=1400, height=900):
        self.executable = executable or find_chromium()
        self.width, self.height = width, height
        self.errors, self.failed = [], []
        self._next, self._buffer = 0, b""

    def __enter__(self):
        self._profile = tempfile.mkdtemp(prefix="workbench-chromium-")
        to_browser, self._write = os.pipe()
        self._read, from_browser = os.pipe()
        flags = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--remote-debugging-pipe",
            f"--user-data-dir={self._profile}",
            f"--window-size={self.width},{self.height}",
            "about:blank",
        ]

        def descriptors():  # the protocol's fds 3 and 4 (copies first: the pipes may be 3, 4)
            reading, writing = os.dup(to_browser), os.dup(from_browser)
            os.dup2(reading, 3)
            os.dup2(writing, 4)

        # close_fds runs after preexec_fn in the child: keep 3 and 4 open
        self._process = subprocess.Popen(
            [self.executable, *flags],
            pass_fds=(3, 4),
            preexec_fn=descriptors,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_browser)
        os.close(from_browser)
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=self.width,
            height=self.height,
            deviceScaleFactor=1,
            mobile=False,
        )
        return self

    def __exit__(self, *exc):
        try:
            self.call("Browser.close")
        except (OSError, RuntimeError):
            pass
        self._process.wait(timeout=30)
        os.close(self._write)
        os.close(self._read)
        shutil.rmtree(self._profile, ignore_errors=True)

    def _send(self, message):
        os.write(self._write, json.dumps(message).encode() + b"\0")

    def _receive(self):
        while b"\0" not in self._buffer:
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the protocol pipe")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def _event(self, message):
        method, params = message.get("method"), message.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") == "error":
            self.errors.append(" ".join(str(a.get("value", a)) for a in params.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            self.errors.append(params["exceptionDetails"].get("text", "exception"))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            self.errors.append(params["entry"].get("text", ""))
        elif method == "Network.loadingFailed":
            self.failed.append(params.get("errorText", "failed"))
        return method

    def call(self, method, session=False, **params):
        """Send one command and return its result (events seen meanwhile are kept)."""
        self._next += 1
        message = {"id": self._next, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        self._send(message)
        while True:
            reply = self._receive()
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._event(reply)

    def open(self, path):
        """Load a local file and wait for its load event."""
        self.call("Page.navigate", session=True, url=Path(path).resolve().as_uri())
        while self._event(self._receive()) != "Page.loadEventFired":
            pass

    def evaluate(self, expression):
        """The value of a JavaScript expression in the page."""
        result = self.call(
            "Runtime.evaluate",
            session=True,
            expression=expression,
            returnByValue=True,
            awaitPromise=True,
        )
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression!r}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path, y=0, height=None):
        """A PNG of the page from `y` [px], `height` tall (the window's by default)."""
        clip = {"x": 0, "y": y, "width": self.width, "height": height or self.height, "scale": 1}
        data = self.call(
            "Page.captureScreenshot",
            session=True,
            format="png",
            clip=clip,
            captureBeyondViewport=True,
        )["data"]
        Path(path).write_bytes(base64.b64decode(data))


def main(argv=None):
    import argparse  # noqa: PLC0415

    parser = argparse.ArgumentParser(description="screenshot a page in headless Chromium")
    parser.add_argument("page")
    parser.add_argument("png")
    parser.add_argument("--y", type=int, default=0)
    parser.add_argument("--height", type=int, default=900)
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--find", help="scroll to the first element matching this CSS selector")
    args = parser.parse_args(argv)
    with Browser(width=args.width, height=args.height) as browser:
        browser.open(args.page)
        y = args.y
        if args.find:
            y = int(
                browser.evaluate(
                    f"document.querySelector({json.dumps(args.find)})"
                    ".getBoundingClientRect().top + window.scrollY"
                )
                or 0
            )
        size = browser.evaluate(
            "[document.documentElement.scrollWidth, document.documentElement.scrollHeight]"
        )
        browser.screenshot(args.png, y=y, height=args.height)
        print(f"page {size[0]} x {size[1]} px; shot from y = {y}", file=sys.stderr)


if __name__ == "__main__":
    main()
