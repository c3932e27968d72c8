#!/usr/bin/env python3
"""The HTML report in a real browser (issue 19): a fit (two views, with a truth) and a study, each
written with --report, loaded by Debian's chromium headless through the DevTools protocol (a
minimal WebSocket client below, Python's standard library only). Asserts no console error, no
exception, every image decoded (naturalWidth > 0), and no horizontal scrolling on a phone-sized
screen; writes screenshots. Exit 77 (skipped) without chromium.
Usage: check_report.py MATFIT [--screenshot PNG]"""
import base64
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

MATFIT = sys.argv[1]
SHOT = sys.argv[sys.argv.index("--screenshot") + 1] if "--screenshot" in sys.argv else None
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if not CHROMIUM:
    print("check_report: chromium is not installed (scripts/install-deps.sh --with-chromium); skipped")
    sys.exit(77)


def fail(msg):
    print("check_report: FAIL: " + msg)
    sys.exit(1)


def run(*args):
    r = subprocess.run([MATFIT, *args], capture_output=True, text=True)
    if r.returncode != 0:
        fail("matfit %s: exit %d: %s" % (" ".join(args), r.returncode, r.stdout + r.stderr))
    return r.stdout


class Socket:
    """A WebSocket client for one DevTools connection (RFC 6455: client frames masked, text only)."""

    def __init__(self, url):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
        self.s = socket.create_connection((m.group(1), int(m.group(2))), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall(("GET %s HTTP/1.1\r\nHost: %s:%s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                        "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n"
                        % (m.group(3), m.group(1), m.group(2), key)).encode())
        reply = b""
        while b"\r\n\r\n" not in reply:
            reply += self.s.recv(4096)
        if b" 101 " not in reply.split(b"\r\n")[0]:
            fail("websocket handshake: %r" % reply[:200])
        self.buffer = reply.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0
        self.events = []

    def _read(self, n):
        while len(self.buffer) < n:
            chunk = self.s.recv(1 << 20)
            if not chunk:
                fail("DevTools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def send(self, method, **params):
        self.next_id += 1
        data = json.dumps({"id": self.next_id, "method": method, "params": params}).encode()
        header = bytes([0x81])
        n = len(data)
        header += bytes([0x80 | n]) if n < 126 else (bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536
                                                      else bytes([0x80 | 127]) + struct.pack(">Q", n))
        mask = os.urandom(4)
        self.s.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))
        return self.next_id

    def receive(self):
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            message += self._read(n)
            if b0 & 0x80:
                return json.loads(message)

    def call(self, method, **params):
        i = self.send(method, **params)
        while True:
            m = self.receive()
            if m.get("id") == i:
                if "error" in m:
                    fail("%s: %s" % (method, m["error"]))
                return m.get("result", {})
            self.events.append(m)

    def wait(self, method, seconds=60):
        end = time.time() + seconds
        while time.time() < end:
            for k, e in enumerate(self.events):
                if e.get("method") == method:
                    return self.events.pop(k)
            self.events.append(self.receive())
        fail("no %s within %d s" % (method, seconds))


def errors(events):
    out = []
    for e in events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console.%s: %s" % (p["type"], [a.get("value") for a in p.get("args", [])]))
        elif m == "Runtime.exceptionThrown":
            out.append("exception: %s" % p.get("exceptionDetails", {}).get("text"))
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            out.append("log: %s %s" % (p["entry"].get("text"), p["entry"].get("url", "")))
    return out


def check(ws, path, images, screenshot=None):
    for width, height, mobile in ((390, 844, True), (1400, 900, False)):
        ws.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=mobile)
        ws.events.clear()
        ws.call("Page.navigate", url="file://" + os.path.abspath(path))
        ws.wait("Page.loadEventFired")
        time.sleep(0.2)
        state = json.loads(ws.call("Runtime.evaluate", returnByValue=True, expression=(
            "JSON.stringify({images: Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, "
            "i.naturalWidth]), scroll: document.documentElement.scrollWidth, inner: window.innerWidth, "
            "svgs: document.querySelectorAll('svg').length})"))["result"]["value"])
        found = errors(ws.events)
        if found:
            fail("%s at %dpx: %s" % (path, width, found))
        if len(state["images"]) != images:
            fail("%s: %d images, expected %d" % (path, len(state["images"]), images))
        bad = [src for src, complete, w in state["images"] if not complete or w <= 0]
        if bad:
            fail("%s: images that did not decode: %s" % (path, bad))
        if state["scroll"] > state["inner"] + 1:
            fail("%s at %dpx: the page scrolls sideways (%d px wide)" % (path, width, state["scroll"]))
        if mobile is False and screenshot:
            png = base64.b64decode(ws.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)["data"])
            with open(screenshot, "wb") as f:
                f.write(png)
    return state


def main():
    work = tempfile.mkdtemp(prefix="matfit_report_")
    try:
        scene = {"camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35,
                            "width": 96, "height": 80},
                 "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [14, 14, 14]}],
                 "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]}
        other = dict(scene, lights=[{"type": "point", "position": [-3, 1, 3], "intensity": [9, 9, 9]}])
        truth = '{"model": "plastic", "kd": [0.6, 0.35, 0.2], "alpha": 0.08, "eta": 1.5}'
        for name, s in (("a", scene), ("b", other)):
            with open(os.path.join(work, name + ".json"), "w") as f:
                json.dump(s, f)
            run("render", os.path.join(work, name + ".json"), "--material", truth, "-o", os.path.join(work, name + ".exr"))
        fit = os.path.join(work, "fit")
        run("fit", os.path.join(work, "a.json"), os.path.join(work, "a.exr"), "--view", os.path.join(work, "b.json"),
            os.path.join(work, "b.exr"), "--model", "plastic", "--truth", truth, "-q", "--report", "-o", fit)
        study = os.path.join(work, "study")
        with open(os.path.join(work, "truth.json"), "w") as f:
            f.write('{"model": "phong", "kd": [0.6, 0.3, 0.2], "ks": 0.4, "b_deg": 12}')
        run("study", os.path.join(work, "a.json"), "--truth", os.path.join(work, "truth.json"), "--sweep",
            "population=8,16", "--repeats", "2", "--generations", "3", "--report", "-o", study)

        browser = subprocess.Popen([CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                    "--remote-debugging-port=0", "--user-data-dir=" + os.path.join(work, "profile"),
                                    "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            url = None
            end = time.time() + 60
            while url is None and time.time() < end:
                line = browser.stderr.readline()
                m = re.search(r"DevTools listening on (ws://\S+)", line)
                if m:
                    url = m.group(1)
            if not url:
                fail("chromium did not start its DevTools server")
            port = re.match(r"ws://[^:]+:(\d+)", url).group(1)
            pages = json.load(urllib.request.urlopen("http://127.0.0.1:%s/json/list" % port))
            page = [p for p in pages if p.get("type") == "page"][0]
            ws = Socket(page["webSocketDebuggerUrl"])
            for domain in ("Page.enable", "Runtime.enable", "Log.enable"):
                ws.call(domain)
            state = check(ws, os.path.join(fit, "report.html"), 6, SHOT)
            if state["svgs"] != 1:
                fail("fit report: %d charts, expected the convergence" % state["svgs"])
            state = check(ws, os.path.join(study, "report.html"), 0)
            if state["svgs"] != 1:
                fail("study report: %d panels, expected one per sweep (1)" % state["svgs"])
        finally:
            browser.kill()
            browser.wait()
        print("check_report: the fit's and the study's reports load in %s with every image and no error"
              % subprocess.run([CHROMIUM, "--version"], capture_output=True, text=True).stdout.strip())
    finally:
        shutil.rmtree(work, ignore_errors=True)


main()
