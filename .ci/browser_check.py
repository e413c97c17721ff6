#!/usr/bin/env python3
"""Opens an HTML report in headless Chromium through the DevTools protocol (standard library only:
a minimal WebSocket client below) and checks it at two window sizes.

    browser_check.py BROWSER INDEX_HTML SCREENSHOT_DIR

Fails (exit 1) on: a console error or an uncaught exception, a failed or non-local request, an
image that did not load (naturalWidth 0), a local href/src naming a missing file, a page wider than
its window (horizontal scrolling on the phone). Writes laptop.png and phone.png.
"""
import base64
import html.parser
import json
import os
import pathlib
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request

SIZES = [("laptop", 1366, 900, False), ("phone", 390, 844, True)]
TIMEOUT_S = 60


class WebSocket:
    """A WebSocket client (RFC 6455) for one local DevTools connection: text frames only."""

    def __init__(self, url):
        u = urllib.parse.urlparse(url)
        self.sock = socket.create_connection((u.hostname, u.port), timeout=TIMEOUT_S)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (f"GET {u.path} HTTP/1.1\r\nHost: {u.hostname}:{u.port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n")
        self.sock.sendall(req.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("DevTools closed the connection during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise RuntimeError(f"WebSocket handshake refused: {head[:200]!r}")
        self.buf = head.split(b"\r\n\r\n", 1)[1]

    def send(self, text):
        data = text.encode()
        n = len(data)
        if n < 126:
            hdr = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 1 << 16:
            hdr = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            hdr = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        mask = os.urandom(4)
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(hdr + mask + body)

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise RuntimeError("DevTools closed the connection")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        parts = []
        while True:
            b0, b1 = self._read(2)
            op, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack("!H", self._read(2))
            elif n == 127:
                (n,) = struct.unpack("!Q", self._read(8))
            mask = self._read(4) if b1 & 0x80 else None
            data = self._read(n)
            if mask:
                data = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
            if op == 8:
                raise RuntimeError("DevTools closed the WebSocket")
            if op == 9:  # ping: answer with a pong (masked, as a client must)
                m = os.urandom(4)
                self.sock.sendall(struct.pack("!BB", 0x8A, 0x80 | len(data)) + m +
                                  bytes(b ^ m[i % 4] for i, b in enumerate(data)))
                continue
            if op in (0, 1, 2):
                parts.append(data)
                if b0 & 0x80:
                    return b"".join(parts).decode()


class Cdp:
    def __init__(self, ws):
        self.ws, self.next_id, self.events = ws, 0, []

    def call(self, method, **params):
        self.next_id += 1
        my = self.next_id
        self.ws.send(json.dumps({"id": my, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_for(self, method, timeout=TIMEOUT_S):
        end = time.time() + timeout
        while time.time() < end:
            for i, e in enumerate(self.events):
                if e.get("method") == method:
                    del self.events[i]
                    return e
            self.events.append(json.loads(self.ws.recv()))
        raise RuntimeError(f"no {method} within {timeout} s")


class Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k in ("href", "src") and v:
                self.refs.append(v)


def local_refs_missing(index):
    p = Refs()
    p.feed(index.read_text(encoding="utf-8"))
    missing = []
    for r in p.refs:
        u = urllib.parse.urlparse(r)
        if u.scheme or r.startswith("#") or r.startswith("//"):
            if u.scheme not in ("", "data"):
                missing.append(f"{r} (not a local file: the report must work offline)")
            continue
        if not (index.parent / urllib.parse.unquote(u.path)).exists():
            missing.append(r)
    return len(p.refs), missing


def main():
    browser, index, shots = sys.argv[1], pathlib.Path(sys.argv[2]).resolve(), pathlib.Path(sys.argv[3])
    problems = []
    n_refs, missing = local_refs_missing(index)
    problems += [f"missing file: {m}" for m in missing]
    print(f"browser-check: {index}: {n_refs} links and images, {len(missing)} missing")
    profile = tempfile.mkdtemp(prefix="browser-check-")
    proc = subprocess.Popen(
        [browser, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-extensions", "--disable-background-networking", "--disable-sync",
         "--hide-scrollbars", "--remote-debugging-port=0", "--remote-debugging-address=127.0.0.1",
         f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        port_file = pathlib.Path(profile) / "DevToolsActivePort"
        end = time.time() + TIMEOUT_S
        while not (port_file.exists() and port_file.read_text().strip()):
            if time.time() > end or proc.poll() is not None:
                raise RuntimeError("chromium did not open its DevTools port: "
                                   + proc.stderr.read1(4000).decode(errors="replace") if proc.poll() is not None else "timeout")
            time.sleep(0.1)
        port = port_file.read_text().split()[0]
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10))
        page = next(t for t in targets if t.get("type") == "page")
        cdp = Cdp(WebSocket(page["webSocketDebuggerUrl"]))
        for domain in ("Page", "Runtime", "Log", "Network"):
            cdp.call(f"{domain}.enable")
        for name, w, h, mobile in SIZES:
            cdp.events.clear()
            cdp.call("Emulation.setDeviceMetricsOverride", width=w, height=h, deviceScaleFactor=1, mobile=mobile)
            t0 = time.time()
            cdp.call("Page.navigate", url=index.as_uri())
            cdp.wait_for("Page.loadEventFired")
            load_s = time.time() - t0
            state = json.loads(cdp.call("Runtime.evaluate", returnByValue=True, expression="""JSON.stringify({
                images: document.images.length,
                broken: [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.getAttribute('src')),
                svgs: document.querySelectorAll('svg').length,
                scrollWidth: document.documentElement.scrollWidth,
                innerWidth: window.innerWidth})""")["result"]["value"])
            shot = cdp.call("Page.captureScreenshot", format="png")
            (shots / f"{name}.png").write_bytes(base64.b64decode(shot["data"]))
            # Drain what arrived (console messages, log entries, requests) after the load.
            cdp.call("Runtime.evaluate", expression="0")
            for e in cdp.events:
                m, p = e.get("method"), e.get("params", {})
                if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                    problems.append(f"{name}: console error: {p.get('args')}")
                elif m == "Runtime.exceptionThrown":
                    problems.append(f"{name}: exception: {p.get('exceptionDetails', {}).get('text')}")
                elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                    problems.append(f"{name}: console error: {p['entry'].get('text')} {p['entry'].get('url', '')}")
                elif m == "Network.requestWillBeSent":
                    url = p.get("request", {}).get("url", "")
                    if not (url.startswith("file:") or url.startswith("data:")):
                        problems.append(f"{name}: request to the network: {url}")
                elif m == "Network.loadingFailed":
                    problems.append(f"{name}: failed to load: {p.get('errorText')} ({p.get('type')})")
            problems += [f"{name}: image did not load: {b}" for b in state["broken"]]
            if state["scrollWidth"] > state["innerWidth"] + 1:
                problems.append(f"{name}: the page is {state['scrollWidth']} px wide in a {state['innerWidth']} px window")
            print(f"browser-check: {name} {w}x{h}: loaded in {load_s:.2f} s, {state['images']} images "
                  f"({len(state['broken'])} broken), {state['svgs']} inline SVG, page width "
                  f"{state['scrollWidth']} px; screenshot {shots / (name + '.png')}")
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(profile, ignore_errors=True)
    if problems:
        for p in problems:
            print(f"browser-check: FAIL {p}", file=sys.stderr)
        sys.exit(1)
    print("browser-check: ok (no console error, every image loaded, nothing from the network)")


if __name__ == "__main__":
    main()
