"""Open a page in a real headless Chromium and report what a reader would meet: which images
loaded, what the console and the network said, and a screenshot of the whole page.

Debian's ``chromium`` runs headless, without sandbox, GPU or network (every host name resolves
to nothing, no background traffic); it is driven over the DevTools protocol with tornado's
WebSocket client (tornado comes with dask's distributed, a dependency of the project).

``python -m tests.paper.chromium PAGE.html SHOT.png`` prints the report and writes the
screenshot.
"""

from __future__ import annotations

import asyncio
import base64
import json
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

__all__ = ["find_chromium", "PageReport", "open_page", "CHROMIUM_FLAGS"]

#: Headless, no sandbox (root in a container), no GPU, and no network at all.
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--no-default-browser-check", "--disable-extensions", "--disable-sync",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-default-apps", "--disable-domain-reliability",
                  "--metrics-recording-only", "--safebrowsing-disable-auto-update",
                  "--host-resolver-rules=MAP * ~NOTFOUND", "--hide-scrollbars",
                  "--window-size=1400,1000", "--remote-debugging-port=0")


def find_chromium() -> Optional[str]:
    """The chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class PageReport:
    """What the page did in the browser.

    Attributes
    ----------
    images : list of (src, complete, natural width, natural height)
    console : list of str
        Console messages of level error or warning, uncaught exceptions, log entries of level
        error (a resource that failed to load is one) and failed requests.
    title : str
    screenshot : bytes
        PNG of the whole page.
    """

    images: list = field(default_factory=list)
    console: list = field(default_factory=list)
    title: str = ""
    screenshot: bytes = b""

    @property
    def broken_images(self) -> list:
        return [i for i in self.images if not (i[1] and i[2] > 0 and i[3] > 0)]


class _DevTools:
    def __init__(self, socket):
        self.socket = socket
        self.next_id = 0
        self.events: list[dict] = []

    async def call(self, method: str, session: Optional[str] = None, **params) -> dict:
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        await self.socket.write_message(json.dumps(message))
        while True:
            reply = json.loads(await self.socket.read_message())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    async def wait_for(self, method: str, timeout: float) -> None:
        if any(e.get("method") == method for e in self.events):
            return
        async def read():
            while True:
                event = json.loads(await self.socket.read_message())
                self.events.append(event)
                if event.get("method") == method:
                    return
        await asyncio.wait_for(read(), timeout)

    async def drain(self, seconds: float) -> None:
        try:
            await asyncio.wait_for(self._forever(), seconds)
        except asyncio.TimeoutError:
            pass

    async def _forever(self):
        while True:
            self.events.append(json.loads(await self.socket.read_message()))


def _messages(events: list[dict]) -> list[str]:
    found = []
    for event in events:
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "warning",
                                                                           "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in
                            params.get("args", []))
            found.append(f"console.{params['type']}: {text}")
        elif method == "Runtime.exceptionThrown":
            found.append(f"exception: {params['exceptionDetails'].get('text', '')}")
        elif method == "Log.entryAdded" and params["entry"].get("level") in ("error", "warning"):
            entry = params["entry"]
            found.append(f"log {entry['level']}: {entry.get('text', '')} {entry.get('url', '')}")
        elif method == "Network.loadingFailed":
            found.append(f"request failed: {params.get('errorText', '')}")
    return found


async def _visit(browser_url: str, page: Path, timeout: float) -> PageReport:
    from tornado.websocket import websocket_connect

    socket = await websocket_connect(browser_url, max_message_size=256 * 1024 * 1024)
    tools = _DevTools(socket)
    target = await tools.call("Target.createTarget", url="about:blank")
    session = (await tools.call("Target.attachToTarget", targetId=target["targetId"],
                                flatten=True))["sessionId"]
    for domain in ("Page", "Runtime", "Log", "Network"):
        await tools.call(f"{domain}.enable", session)
    await tools.call("Page.navigate", session, url=page.resolve().as_uri())
    await tools.wait_for("Page.loadEventFired", timeout)
    await tools.drain(0.5)  # late console messages
    state = await tools.call(
        "Runtime.evaluate", session, returnByValue=True,
        expression="({title: document.title, images: Array.from(document.images).map("
                   "i => [i.getAttribute('src'), i.complete, i.naturalWidth, i.naturalHeight])})")
    value = state["result"]["value"]
    metrics = await tools.call("Page.getLayoutMetrics", session)
    size = metrics.get("cssContentSize") or metrics["contentSize"]
    shot = await tools.call("Page.captureScreenshot", session, format="png",
                            captureBeyondViewport=True,
                            clip={"x": 0, "y": 0, "width": size["width"],
                                  "height": size["height"], "scale": 1})
    socket.close()
    return PageReport([tuple(i) for i in value["images"]], _messages(tools.events),
                      value["title"], base64.b64decode(shot["data"]))


def open_page(page, chromium: Optional[str] = None, timeout: float = 60.0) -> PageReport:
    """Load ``page`` (an HTML file) in headless Chromium; see :class:`PageReport`."""
    chromium = chromium or find_chromium()
    if chromium is None:
        raise FileNotFoundError("chromium is not installed (apt-get install chromium)")
    profile = tempfile.mkdtemp(prefix="wksviewer-chromium-")
    try:
        process = subprocess.Popen([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                                    "about:blank"], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE, text=True)
        try:
            url = None
            for line in process.stderr:
                match = re.search(r"DevTools listening on (ws://\S+)", line)
                if match:
                    url = match.group(1)
                    break
            if url is None:
                raise RuntimeError(f"{chromium} did not start its DevTools server")
            # keep reading its log, or a full pipe would stall the browser
            threading.Thread(target=process.stderr.read, daemon=True).start()
            return asyncio.run(_visit(url, Path(page), timeout))
        finally:
            process.terminate()
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    finally:
        _remove_profile(profile)


def _remove_profile(profile: str) -> None:
    """Remove Chromium's profile folder. Its helper processes outlive the browser's by a
    moment and may still write there ("Directory not empty: 'Default'" failed a run once):
    tried again for a few seconds, then left to the system's temporary files."""
    for _ in range(25):
        try:
            shutil.rmtree(profile)
            return
        except FileNotFoundError:
            return
        except OSError:
            time.sleep(0.2)
    shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    report = open_page(sys.argv[1])
    if len(sys.argv) > 2:
        Path(sys.argv[2]).write_bytes(report.screenshot)
    print(f"title: {report.title}; {len(report.images)} images, broken: {report.broken_images}")
    for message in report.console:
        print(message)
