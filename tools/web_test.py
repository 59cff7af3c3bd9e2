#!/usr/bin/env python3
"""The web page in a real browser (tools/web.sh test; docs/web.md). With --measure (tools/web.sh
measure): the default scene's time to ready, bake and steady frame in the same browser.

Serves target/web/ on a free loopback port, opens the page in headless Chromium on its WebGPU
adapter (SwiftShader here), waits until the title says `skylut: ready`, takes a screenshot of
the canvas through the DevTools protocol and holds it to skylut's native headless render of the
same scene and size (`skylut render`). The tolerance is checked too: the native renders of the
same scene without its sky, its terrain or its aerial perspective must each fail it.

Prints why and exits 0 where the browser cannot be started (a skip, never silent); exits 1 on a
page error or a frame that differs. The pictures and numbers stay in target/web-test/.
Only the standard library: the DevTools protocol's WebSocket is spoken here.
"""

import base64
import functools
import http.server
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
import zlib

# The page's scene, as the address gives it and as `skylut render` options give it.
WIDTH, HEIGHT = 480, 270
QUERY = os.environ.get("SKYLUT_WEB_QUERY", f"quality=fast&width={WIDTH}&height={HEIGHT}")
RENDER_OPTIONS = ["--quality", "fast", "--width", str(WIDTH), "--height", str(HEIGHT)]
# The frame held against the native one: RMS over every pixel and channel, and the worst mean
# of a block of 30 × 30 pixels (8-bit levels). The same WGSL on two software GPUs differs by
# rounding and by the dither of another frame index (measured: RMS 0.88, worst block 0.67); a
# frame without its sky, terrain or aerial perspective differs by tens of levels (the negative
# controls below check that it fails), and orders 9-56 % too bright by 2.8 and 6.9.
RMS_TOLERANCE = 2.0
BLOCK = 30
BLOCK_TOLERANCE = 2.0
# Each scattering order's radiance summed over the table, the page's against the native bake's
# (a table set's manifest, provenance.orders): relative, per channel.
ORDER_TOLERANCE = 0.002
# A table too large for WebGPU's adapters (3D textures of at most 2048 texels a side).
TOO_LARGE_QUERY = "bake.scattering_size=%5B8,16,4096,16%5D"
# Frames drawn after ready before the frame time is read (the first carries the compiles).
STEADY_FRAMES = 3
READY_TIMEOUT_S = 900
OUT = "target/web-test"

CHROMIUM_FLAGS = [
    "--headless=new", "--no-sandbox", "--enable-unsafe-webgpu", "--enable-features=Vulkan",
    "--use-vulkan=swiftshader", "--use-webgpu-adapter=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-gpu-sandbox",
    # The compositor on ANGLE's SwiftShader: without it a WebGPU canvas has no shared-image
    # backing here and its first presented frame destroys the device (chromium.log says
    # "Could not find SharedImageBackingFactory").
    "--use-gl=angle", "--use-angle=swiftshader",
    # This machine's network is closed: no background connections, no first-run work.
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-quic", "--force-device-scale-factor=1",
    "--window-size=1400,900", "--remote-debugging-port=0", "--enable-logging=stderr", "--log-level=0",
]


def log(text):
    print(text, file=sys.stderr, flush=True)


def skip(why):
    print(f"== web test skipped: {why}")
    sys.exit(0)


class WebSocket:
    """A WebSocket client for the DevTools protocol: text frames, masked, no extensions."""

    def __init__(self, url):
        assert url.startswith("ws://")
        host_port, _, path = url[len("ws://"):].partition("/")
        host, _, port = host_port.partition(":")
        self.sock = socket.create_connection((host, int(port)), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        response = b""
        while b"\r\n\r\n" not in response:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("the DevTools socket closed during its handshake")
            response += chunk
        if b" 101 " not in response.split(b"\r\n", 1)[0]:
            raise RuntimeError(f"DevTools refused the WebSocket: {response[:200]!r}")
        self.buffer = response.split(b"\r\n\r\n", 1)[1]

    def send(self, text):
        payload = text.encode()
        header = bytes([0x81])
        if len(payload) < 126:
            header += bytes([0x80 | len(payload)])
        elif len(payload) < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack(">H", len(payload))
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", len(payload))
        mask = os.urandom(4)
        masked = bytes(byte ^ mask[index % 4] for index, byte in enumerate(payload))
        self.sock.sendall(header + mask + masked)

    def _read(self, count):
        while len(self.buffer) < count:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise RuntimeError("the DevTools socket closed")
            self.buffer += chunk
        data, self.buffer = self.buffer[:count], self.buffer[count:]
        return data

    def receive(self):
        message = b""
        while True:
            first, second = self._read(2)
            length = second & 0x7F
            if length == 126:
                length = struct.unpack(">H", self._read(2))[0]
            elif length == 127:
                length = struct.unpack(">Q", self._read(8))[0]
            payload = self._read(length)
            opcode = first & 0x0F
            if opcode == 0x8:
                raise RuntimeError("the DevTools socket was closed by the browser")
            if opcode in (0x9, 0xA):
                continue
            message += payload
            if first & 0x80:
                return message.decode()


class DevTools:
    """One page's DevTools session: commands answered by id, events skipped."""

    def __init__(self, url):
        self.socket = WebSocket(url)
        self.next_id = 0
        # The page's console and its exceptions, as they arrive between answers.
        self.console = []

    def call(self, method, **params):
        self.next_id += 1
        self.socket.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.receive())
            if message.get("method") == "Runtime.consoleAPICalled":
                self.console.append(" ".join(str(arg.get("value", arg.get("description", "")))
                                             for arg in message["params"]["args"]))
            elif message.get("method") == "Runtime.exceptionThrown":
                self.console.append(str(message["params"]["exceptionDetails"]))
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message["result"]

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result["result"].get("value")


def decode_png(data):
    """8-bit RGB or RGBA PNG bytes to (width, height, rows of RGB triples)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    offset, chunks, header = 8, [], None
    while offset < len(data):
        length, kind = struct.unpack(">I4s", data[offset:offset + 8])
        body = data[offset + 8:offset + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            chunks.append(body)
        offset += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0, f"PNG kind {header}"
    channels = 3 if colour == 2 else 4
    raw = zlib.decompress(b"".join(chunks))
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for x in range(stride):
            left = line[x - channels] if x >= channels else 0
            up = previous[x]
            corner = previous[x - channels] if x >= channels else 0
            if kind == 1:
                line[x] = (line[x] + left) & 0xFF
            elif kind == 2:
                line[x] = (line[x] + up) & 0xFF
            elif kind == 3:
                line[x] = (line[x] + (left + up) // 2) & 0xFF
            elif kind == 4:
                estimate = left + up - corner
                pa, pb, pc = abs(estimate - left), abs(estimate - up), abs(estimate - corner)
                predictor = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                line[x] = (line[x] + predictor) & 0xFF
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        previous = line
    return width, height, rows


def compare(a, b):
    """(RMS over pixels and channels, worst block mean difference, that block) of two frames."""
    (width, height, rows_a), (width_b, height_b, rows_b) = a, b
    if (width, height) != (width_b, height_b):
        raise RuntimeError(f"frames of {width} × {height} and {width_b} × {height_b} pixels")
    squares = 0
    for row_a, row_b in zip(rows_a, rows_b):
        for pixel_a, pixel_b in zip(row_a, row_b):
            squares += sum((p - q) ** 2 for p, q in zip(pixel_a, pixel_b))
    rms = (squares / (width * height * 3)) ** 0.5
    worst, where = 0.0, None
    for top in range(0, height - BLOCK + 1, BLOCK):
        for left in range(0, width - BLOCK + 1, BLOCK):
            for channel in range(3):
                total = sum(rows_a[y][x][channel] - rows_b[y][x][channel]
                            for y in range(top, top + BLOCK) for x in range(left, left + BLOCK))
                mean = abs(total) / BLOCK ** 2
                if mean > worst:
                    worst, where = mean, (left, top, "RGB"[channel])
    return rms, worst, where


def passes(rms, worst):
    return rms <= RMS_TOLERANCE and worst <= BLOCK_TOLERANCE


def native_render(skylut, out, scene_text):
    scene = os.path.join(OUT, os.path.basename(out) + ".toml")
    with open(scene, "w") as file:
        file.write(scene_text)
    log(f"== native render: {out}")
    subprocess.run([skylut, "render", scene, *RENDER_OPTIONS, "--out", out], check=True,
                   stdout=subprocess.DEVNULL)
    with open(out, "rb") as file:
        return decode_png(file.read())


def serve(folder):
    handler = functools.partial(QuietHandler, directory=folder)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def start_chromium(chromium, profile, flags=None):
    flags = CHROMIUM_FLAGS if flags is None else flags
    process = subprocess.Popen([chromium, *flags, f"--user-data-dir={profile}",
                                "about:blank"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    for line in process.stderr:
        if "DevTools listening on ws://" in line:
            port = int(line.split("ws://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1])
            # The rest of its log goes to a file (the GPU process's messages are there).
            def keep_log():
                with open(os.path.join(OUT, "chromium.log"), "w") as file:
                    for rest in process.stderr:
                        file.write(rest)
            threading.Thread(target=keep_log, daemon=True).start()
            return process, port
        if time.time() > deadline:
            break
    process.kill()
    return None, None


def open_page(chromium, flags=None):
    """(Chromium's process, the DevTools session of a new blank page in it), the page's console
    kept and its viewport 1400 × 900 at scale 1; (None, None) where Chromium did not start."""
    process, port = start_chromium(chromium, tempfile.mkdtemp(prefix="skylut-chromium-"), flags)
    if process is None:
        return None, None
    try:
        request = urllib.request.Request(f"http://127.0.0.1:{port}/json/new?about:blank",
                                         method="PUT")
        page = DevTools(json.load(urllib.request.urlopen(request, timeout=30))["webSocketDebuggerUrl"])
        page.call("Page.enable")
        page.call("Runtime.enable")
        page.call("Emulation.setDeviceMetricsOverride", width=1400, height=900,
                  deviceScaleFactor=1, mobile=False)
        return process, page
    except Exception:
        process.kill()
        raise


def wait_for(page, expression, done, deadline):
    """Evaluates `expression` on the page until `done(value)` or time.time() passes
    `deadline`; returns the last value."""
    while True:
        value = page.evaluate(expression)
        if done(value) or time.time() > deadline:
            return value
        time.sleep(0.25)


def wait_settled(page, deadline):
    """The page's title once it says ready or error (or whatever it says at the deadline)."""
    return wait_for(page, "document.title",
                    lambda title: (title or "").startswith(("skylut: ready", "skylut: error")),
                    deadline) or ""


def wait_steady(page, deadline):
    """window.skylut after STEADY_FRAMES more frames than it shows now."""
    frames = json.loads(page.evaluate("JSON.stringify(window.skylut)"))["frames"]
    return json.loads(wait_for(page, "JSON.stringify(window.skylut)",
                               lambda state: json.loads(state)["frames"] >= frames + STEADY_FRAMES,
                               deadline))


def page_without_webgpu(chromium, base):
    """(title, the page's error text) of the page in Chromium with WebGPU off."""
    flags = [flag for flag in CHROMIUM_FLAGS if "webgpu" not in flag.lower()]
    flags.append("--disable-webgpu")
    process, page = open_page(chromium, flags)
    if process is None:
        return "Chromium did not start", ""
    try:
        page.call("Page.navigate", url=f"{base}/?{QUERY}")
        title = wait_settled(page, time.time() + 60)
        shown = page.evaluate("(() => { const box = document.getElementById('error');"
                              " return getComputedStyle(box).display != 'none' ? box.textContent : ''; })()")
        return title, shown or ""
    finally:
        process.kill()


def measure(chromium, base, queries):
    """For each address query: seconds from navigation to ready, bakeMs, the steady frameMs."""
    lines = []
    for query in queries:
        process, page = open_page(chromium)
        if process is None:
            skip("Chromium did not open its DevTools port within 60 s")
        try:
            started = time.time()
            page.call("Page.navigate", url=f"{base}/?{query}")
            title = wait_settled(page, started + READY_TIMEOUT_S)
            ready_s = time.time() - started
            state = {}
            if title.startswith("skylut: ready"):
                state = wait_steady(page, started + READY_TIMEOUT_S)
            lines.append(f"?{query}: {title!r} {ready_s:.1f} s after navigation; bakeMs "
                         f"{state.get('bakeMs') or 0:.0f}; steady frameMs {state.get('frameMs', 0):.0f}; "
                         f"{state.get('tables')}; adapter {state.get('adapter')}")
            log(lines[-1])
        finally:
            process.kill()
    return lines


def main():
    os.makedirs(OUT, exist_ok=True)
    skylut = os.environ.get("SKYLUT", "target/release/skylut")
    if not os.path.exists("target/web/index.html"):
        raise SystemExit("target/web/ holds no page: run tools/web.sh build (tools/web.sh test does)")
    chromium = next((path for path in ("/usr/bin/chromium", "/usr/bin/chromium-browser")
                     if os.path.exists(path)), None)
    if chromium is None:
        skip("no Chromium (Debian's chromium package) on this machine")
    server = serve("target/web")
    base = f"http://127.0.0.1:{server.server_address[1]}"
    if sys.argv[1:] == ["--measure"]:
        # The default scene as a visitor opens it: the fast tables at the default 1280 × 720,
        # and the default (balanced) tables at 480 × 270.
        print("\n".join(measure(chromium, base, ["quality=fast", "width=480&height=270"])))
        server.shutdown()
        return
    url = f"{base}/?{QUERY}"
    process, page = open_page(chromium)
    if process is None:
        skip("Chromium did not open its DevTools port within 60 s")
    try:
        log(f"== opening {url} in headless Chromium")
        started = time.time()
        page.call("Page.navigate", url=url)
        title = wait_settled(page, started + READY_TIMEOUT_S)
        state = page.evaluate("JSON.stringify(window.skylut || null)")
        log(f"== after {time.time() - started:.1f} s: title {title!r}; window.skylut = {state}")
        for line in page.console:
            log(f"   console: {line}")
        if not title.startswith("skylut: ready"):
            if "no WebGPU" in title:
                skip(f"the browser has no WebGPU adapter here ({title})")
            raise SystemExit(f"the page did not get ready: {title or 'no title'}")
        # A few more frames: the screenshot is of a presented frame, the frame time a steady one.
        steady = wait_steady(page, started + READY_TIMEOUT_S)
        state = json.dumps(steady)
        log(f"== steady: frameMs {steady['frameMs']:.0f} after {steady['frames']} frames")
        # The controls show the scene's values (the default scene's sun and effects).
        controls = page.evaluate("[document.getElementById('sun-zenith').value,"
                                 " document.getElementById('terrain').checked,"
                                 " document.getElementById('shadows').checked]")
        rect = page.evaluate(
            "(() => { const r = document.getElementById('skylut').getBoundingClientRect();"
            " return [r.x, r.y, r.width, r.height]; })()")
        if [round(rect[2]), round(rect[3])] != [WIDTH, HEIGHT]:
            raise SystemExit(f"the canvas is drawn at {rect[2]} × {rect[3]}, not {WIDTH} × {HEIGHT}")
        shot = page.call("Page.captureScreenshot", format="png", clip={
            "x": rect[0], "y": rect[1], "width": WIDTH, "height": HEIGHT, "scale": 1})
        screenshot = base64.b64decode(shot["data"])
        # The whole page too, controls and numbers beside the canvas (docs/images/web-page.png).
        height = page.evaluate("document.documentElement.scrollHeight")
        whole = page.call("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                          clip={"x": 0, "y": 0, "width": 1100, "height": height, "scale": 1})
        with open(os.path.join(OUT, "page-whole.png"), "wb") as file:
            file.write(base64.b64decode(whole["data"]))
        with open(os.path.join(OUT, "page.png"), "wb") as file:
            file.write(screenshot)
        with open(os.path.join(OUT, "page-state.json"), "w") as file:
            file.write((state or "null") + "\n")
        # A control that changes the atmosphere re-bakes, a few steps a frame, and the frames go
        # on: five times the aerosols scatter more light into order 2 (measured: green 1.12 ×).
        page.evaluate("(() => { const input = document.getElementById('mie-scale');"
                      " input.value = 5; input.dispatchEvent(new Event('input')); })()")
        current = json.loads(wait_for(
            page, "JSON.stringify(window.skylut)",
            lambda text: json.loads(text)["bakes"] >= 2 and not json.loads(text)["baking"],
            started + READY_TIMEOUT_S))
        rebaked = current if current["bakes"] >= 2 and not current["baking"] else None
        title = page.evaluate("document.title") or ""
        log(f"== after the Mie scale's change: title {title!r}, "
            f"{rebaked and rebaked['bakes']} bakes, re-bake {rebaked and rebaked['bakeMs']:.0f} ms")
        # Tables larger than the browser's adapter allows: refused before any bake, naming the
        # knob, as natively (4096 μ rows: a 3D texture side beyond WebGPU's 2048).
        page.call("Page.navigate", url=url.replace(QUERY, TOO_LARGE_QUERY))
        too_large = wait_settled(page, time.time() + 120)
    finally:
        process.kill()
    try:
        no_webgpu = page_without_webgpu(chromium, base)
    finally:
        server.shutdown()
    page_state = json.loads(state)
    page_frame = decode_png(screenshot)
    native = native_render(skylut, os.path.join(OUT, "native.png"), "")
    rms, worst, where = compare(page_frame, native)
    lines = [f"page against native: RMS {rms:.2f} levels, worst {BLOCK}×{BLOCK} block mean "
             f"{worst:.2f} levels at {where} (tolerance {RMS_TOLERANCE} and {BLOCK_TOLERANCE})"]
    ok = passes(rms, worst)
    # The orders, measured as the bake went, against the native bake of the same tables.
    tables = os.path.join(OUT, "native-tables")
    subprocess.run([skylut, "bake", "--quality", "fast", "--out", tables], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(tables, "manifest.json")) as file:
        native_orders = json.load(file)["provenance"]["orders"]["measures"]
    page_orders = page_state.get("orders") or []
    worst_order = max((abs(p / n - 1.0) for page_order, native_order in zip(page_orders, native_orders)
                       for p, n in zip(page_order["order_radiance"][:3], native_order["order_radiance"][:3])
                       if n > 0), default=float("inf"))
    orders_ok = (len(page_orders) == len(native_orders) and len(page_orders) > 0
                 and worst_order <= ORDER_TOLERANCE)
    lines.append(f"orders 2-{len(page_orders) + 1}: the page's radiance sums against the native "
                 f"bake's, worst {100 * worst_order:.3f} % (tolerance {100 * ORDER_TOLERANCE} %)")
    ok &= orders_ok
    rebake_ok = (rebaked is not None and title.startswith("skylut: ready")
                 and rebaked["orders"][0]["order_radiance"][1]
                 > 1.05 * page_orders[0]["order_radiance"][1])
    lines.append("the Mie scale's slider at 5: " + (
        f"re-baked in {rebaked['bakeMs']:.0f} ms, order 2's green "
        f"{rebaked['orders'][0]['order_radiance'][1] / page_orders[0]['order_radiance'][1]:.2f} × "
        "the first bake's" if rebaked else "no second bake") + ("" if rebake_ok else ": FAILS"))
    ok &= rebake_ok
    controls_ok = controls == ["75", True, False]
    lines.append(f"the controls show the scene: sun zenith {controls[0]}, terrain {controls[1]}, "
                 f"shadows {controls[2]}" + ("" if controls_ok else ": FAILS (75, true, false)"))
    ok &= controls_ok
    lines.append(f"tables beyond the adapter's limits: title {too_large[:160]!r}")
    ok &= too_large.startswith("skylut: error:") and "bake.scattering_size" in too_large
    lines.append(f"a browser without WebGPU: title {no_webgpu[0]!r}, on the page {no_webgpu[1]!r}")
    ok &= no_webgpu[0].startswith("skylut: error:") and bool(no_webgpu[1])
    lines.append(f"page: adapter {page_state['adapter']}, bake {page_state['bakeMs']:.0f} ms, "
                 f"frame {page_state['frameMs']:.0f} ms at {WIDTH} × {HEIGHT} ({page_state['tables']})")
    # The negative controls: a frame missing one of these must fail the same tolerance.
    for effect in ("sky", "terrain", "aerial_perspective"):
        other = native_render(skylut, os.path.join(OUT, f"native-without-{effect}.png"),
                              f"[effects]\n{effect} = false\n")
        rms_without, worst_without, _ = compare(other, native)
        refused = not passes(rms_without, worst_without)
        lines.append(f"native without {effect} against native: RMS {rms_without:.2f}, worst "
                     f"block {worst_without:.2f} levels: {'fails' if refused else 'PASSES'} the tolerance")
        ok &= refused
    with open(os.path.join(OUT, "comparison.txt"), "w") as file:
        file.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    if not ok:
        raise SystemExit(f"the page's frame does not match (pictures in {OUT}/)")
    print(f"== web test passed (pictures in {OUT}/)")


if __name__ == "__main__":
    main()
