"""Debian's headless Chromium driven over the DevTools protocol (python3-websocket).

Chromium is started with --remote-debugging-port=0 and a temporary profile; the port it chose
is the first line of <profile>/DevToolsActivePort. Its page target's WebSocket takes JSON
commands {id, method, params} and answers {id, result | error}; events in between are kept."""
import base64
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request


def chromium_binary():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DevToolsError(Exception):
    pass


class Chromium:
    """One headless Chromium with one page, closed (its whole process group) by close()."""

    def __init__(self, binary, workdir, width=1280, height=1000, start_timeout=40):
        import websocket  # python3-websocket; the caller checked it is there

        self.profile = tempfile.mkdtemp(prefix="chromium-", dir=workdir)
        self.log_path = os.path.join(self.profile, "chromium.log")
        # --no-sandbox: the tests run as root in a network namespace, where Chromium's sandbox
        # cannot start. --disable-gpu: no GPU in a headless VM. HOME: the profile, so nothing of
        # the user's is read or written.
        argv = [binary, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--mute-audio", "--hide-scrollbars", "--window-size=%d,%d" % (width, height),
                "--user-data-dir=" + self.profile, "--remote-debugging-port=0",
                "--remote-allow-origins=*", "about:blank"]
        env = dict(os.environ, HOME=self.profile)
        self._log = open(self.log_path, "w")
        # Its own session, so close() can end Chromium's helper processes (zygote, renderer,
        # GPU/utility) with one signal to the group this Popen started.
        self.proc = subprocess.Popen(argv, stdout=self._log, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True)
        self.events = []
        self._next_id = 0
        self.ws = None
        try:
            port = self._wait_port(start_timeout)
            page = self._page_target(port, start_timeout)
            self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=30, suppress_origin=True)
        except Exception:
            self.close()
            raise

    def _wait_port(self, timeout):
        path = os.path.join(self.profile, "DevToolsActivePort")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise DevToolsError("chromium exited (%d) before DevTools listened:\n%s" % (self.proc.returncode,
                                                                                          self.log_tail()))
            try:
                with open(path) as f:
                    first = f.readline().strip()
                if first.isdigit():
                    return int(first)
            except OSError:
                pass
            time.sleep(0.1)
        raise DevToolsError("no %s after %.0f s:\n%s" % (path, timeout, self.log_tail()))

    def _page_target(self, port, timeout):
        deadline = time.monotonic() + timeout
        while True:
            try:
                with urllib.request.urlopen("http://127.0.0.1:%d/json/list" % port, timeout=5) as r:
                    targets = json.load(r)
                pages = [t for t in targets if t.get("type") == "page" and t.get("webSocketDebuggerUrl")]
                if pages:
                    return pages[0]
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise DevToolsError("no page target on DevTools port %d:\n%s" % (port, self.log_tail()))
            time.sleep(0.2)

    def log_tail(self, lines=20):
        try:
            with open(self.log_path) as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""

    def call(self, method, params=None, timeout=30):
        """Sends one command and returns its result; an error answer raises DevToolsError."""
        self._next_id += 1
        mid = self._next_id
        self.ws.settimeout(timeout)
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params or {}}))
        deadline = time.monotonic() + timeout
        while True:
            if time.monotonic() > deadline:
                raise DevToolsError("%s: no answer within %.0f s" % (method, timeout))
            message = json.loads(self.ws.recv())
            if message.get("id") == mid:
                if "error" in message:
                    raise DevToolsError("%s: %s" % (method, message["error"]))
                return message.get("result", {})
            if "method" in message:
                self.events.append(message)
                del self.events[:-5000]  # bounded: a test's worth

    def evaluate(self, expression, timeout=30):
        """The value of a JavaScript expression in the page (promises awaited)."""
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True},
                      timeout)
        if "exceptionDetails" in r:
            d = r["exceptionDetails"]
            raise DevToolsError("JavaScript %r threw: %s" % (expression[:80], d.get("exception", {}).get(
                "description") or d.get("text")))
        return r.get("result", {}).get("value")

    def wait_for(self, expression, timeout, interval=0.2):
        """Polls `expression` until it is truthy; returns its last value (falsy on timeout)."""
        deadline = time.monotonic() + timeout
        value = None
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(interval)
        return value

    def screenshot_png(self, clip=None):
        """Page.captureScreenshot as PNG bytes; `clip` {x, y, width, height, scale} in CSS px."""
        params = {"format": "png", "captureBeyondViewport": False}
        if clip:
            params["clip"] = clip
        return base64.b64decode(self.call("Page.captureScreenshot", params, 60)["data"])

    def click(self, x, y):
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            params = {"type": kind, "x": x, "y": y}
            if kind != "mouseMoved":
                params.update(button="left", clickCount=1)
            self.call("Input.dispatchMouseEvent", params)

    def close(self):
        if self.ws is not None:
            try:
                self.ws.close()
            except Exception:
                pass
            self.ws = None
        if self.proc.poll() is None:
            for sig, wait in ((signal.SIGTERM, 5), (signal.SIGKILL, 5)):
                try:
                    os.killpg(self.proc.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    self.proc.wait(wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
        # Helpers of the group that outlived the browser process.
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self._log.close()
        shutil.rmtree(self.profile, ignore_errors=True)
