"""Regenerate the README's images from the operational 2000 m case (``make screenshots``).

1. A live run: ``drillriser node`` on ``config/cases/deepwater_2000m_operational.yaml`` with
   ``drillriser feed`` moving the vessel, recorded to ``out/screenshots/live.rrd``.
2. The Rerun web viewer of the installed rerun-sdk (``rerun --serve-web``) shows a compacted
   copy of that recording (``rerun rrd optimize``: the viewer ingests few large chunks much
   faster than the sink's many small ones), served over HTTP by this script. Headless
   Chromium renders it with software WebGL (SwiftShader), driven over the Chrome DevTools
   protocol on a pipe (``--remote-debugging-pipe``: no port, no extra package): the script
   waits until the recording is in and the picture has stopped changing (the time cursor
   follows the data to its end), then captures ``docs/images/rerun_live.png``.
3. ``drillriser watch-circle`` on the same case; its figure is copied to
   ``docs/images/watch_circle.png``.

Every process the script starts is stopped by its own id (its process group) when it ends,
whatever happens. ROS 2 stays on loopback (discovery range LOCALHOST, the shipped Fast DDS
profile config/dds/loopback_only.xml) in domain 66; the viewer and its data server listen on
127.0.0.1 only, and Chromium resolves no host but 127.0.0.1.

Run: ``.venv/bin/python docs/screenshots.py [--duration S] [--skip-live] [--skip-browser]``.
Needs ``/usr/bin/chromium`` (Debian package ``chromium``; ``make screenshots`` installs it).
"""

from __future__ import annotations

import argparse
import base64
import fcntl
import hashlib
import http.server
import io
import json
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"
PARAMS = ROOT / "config" / "drillriser.yaml"
DDS_PROFILE = ROOT / "config" / "dds" / "loopback_only.xml"
OUT = ROOT / "out" / "screenshots"
IMAGES = ROOT / "docs" / "images"
BIN = Path(sys.prefix) / "bin"
DOMAIN_ID = "66"
HOST = "127.0.0.1"
MAX_PNG_BYTES = 1_000_000
WINDOW = (1600, 1000)

_started: list[subprocess.Popen] = []


def log(msg: str) -> None:
    print(f"screenshots: {msg}", flush=True)


def ros_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("ROS_STATIC_PEERS", None)
    env.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        FASTRTPS_DEFAULT_PROFILES_FILE=str(DDS_PROFILE),
        FASTDDS_DEFAULT_PROFILES_FILE=str(DDS_PROFILE),
        ROS_DOMAIN_ID=DOMAIN_ID,
        RMW_IMPLEMENTATION=env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp"),
        AMENT_PREFIX_PATH=str(Path(sys.prefix)),
        ROS_LOG_DIR=env.get("ROS_LOG_DIR", str(ROOT / "out" / "ros_log")),
    )
    return env


def start(cmd: list[str], logfile: Path, **kwargs) -> subprocess.Popen:
    """Start a process in its own process group (so it and its children can be stopped by
    its id), stdout and stderr to ``logfile``."""
    logfile.parent.mkdir(parents=True, exist_ok=True)
    with open(logfile, "wb") as out:
        proc = subprocess.Popen(
            cmd, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True, env=kwargs.pop("env", ros_env()), **kwargs,
        )
    _started.append(proc)
    return proc


def _group_alive(proc: subprocess.Popen) -> bool:
    proc.poll()  # reap the leader if it has exited
    try:
        os.killpg(proc.pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def stop(proc: subprocess.Popen, grace: float = 10.0) -> None:
    """Stop a process we started: SIGINT to it (as Ctrl-C; it stops its own children), then
    SIGTERM and SIGKILL to its process group (its id is the group's id), each time until the
    group is gone or the wait is over."""
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if not _group_alive(proc):
            return
        try:
            if sig == signal.SIGINT:
                if proc.poll() is None:
                    proc.send_signal(sig)
            else:
                os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline and _group_alive(proc):
            time.sleep(0.2)
    proc.poll()


def stop_all() -> None:
    while _started:
        stop(_started.pop())


def wait_for_text(logfile: Path, text: str, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if logfile.exists() and text in logfile.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise RuntimeError(f"{proc.args[0]} exited ({proc.returncode}); see {logfile}")
        time.sleep(0.5)
    raise TimeoutError(f"no '{text}' in {logfile} after {timeout:.0f} s")


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def wait_for_port(port: int, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"{proc.args[0]} exited ({proc.returncode})")
        with socket.socket() as s:
            s.settimeout(1.0)
            if s.connect_ex((HOST, port)) == 0:
                return
        time.sleep(0.3)
    raise TimeoutError(f"nothing listens on {HOST}:{port} after {timeout:.0f} s")


# ---- 1. live run -------------------------------------------------------------------------

def live_run(duration: float) -> Path:
    rrd = OUT / "live.rrd"
    rrd.unlink(missing_ok=True)
    node_log, feed_log = OUT / "node.log", OUT / "feed.log"
    node = start(
        [str(BIN / "drillriser"), "node", "--case", str(CASE.relative_to(ROOT)),
         "--duration", f"{duration + 120:.0f}",  # stopped by us once the feed is done
         "--summary", str(OUT / "summary.json"), "--rerun", str(rrd),
         "--ros-args", "--params-file", str(PARAMS.relative_to(ROOT))],
        node_log,
    )
    log(f"node started (pid {node.pid}, domain {DOMAIN_ID}); waiting for it to run")
    wait_for_text(node_log, "running (domain", node, timeout=180)
    feed = start([str(BIN / "drillriser"), "feed", "--duration", f"{duration:.0f}"], feed_log)
    log(f"feed started (pid {feed.pid}) for {duration:.0f} s")
    try:
        feed.wait(timeout=duration + 60)
    finally:
        stop(feed)
        _started.remove(feed)
    time.sleep(2.0)  # the last frames reach the sink
    stop(node, grace=30.0)  # SIGINT: the node closes its sinks and writes the summary
    _started.remove(node)
    if node.returncode not in (0, -signal.SIGINT, 130):
        raise RuntimeError(f"node exited with {node.returncode}; see {node_log}")
    if not rrd.exists() or rrd.stat().st_size == 0:
        raise RuntimeError(f"the node wrote no {rrd}; see {node_log}")
    log(f"recording {rrd.relative_to(ROOT)} ({rrd.stat().st_size / 1e6:.1f} MB)")
    return rrd


# ---- 2. web viewer + headless Chromium ---------------------------------------------------

class Cdp:
    """A minimal Chrome DevTools protocol client over ``--remote-debugging-pipe``
    (messages are JSON, each ended by a NUL byte; Chromium reads fd 3 and writes fd 4)."""

    def __init__(self, write_fd: int, read_fd: int) -> None:
        self._w, self._r = write_fd, read_fd
        self._buf = b""
        self._id = 0

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self._id += 1
        msg: dict = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            for reply in self._messages(deadline):
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"CDP {method}: {reply['error']}")
                    return reply.get("result", {})

    def _messages(self, deadline: float):
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("no answer from Chromium")
        ready, _, _ = select.select([self._r], [], [], left)
        if not ready:
            raise TimeoutError("no answer from Chromium")
        chunk = os.read(self._r, 1 << 20)
        if not chunk:
            raise RuntimeError("Chromium closed the DevTools pipe")
        self._buf += chunk
        *done, self._buf = self._buf.split(b"\0")
        return [json.loads(m) for m in done if m]


def chromium_binary() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise FileNotFoundError(
        "no chromium: apt-get update && apt-get install -y chromium (make screenshots does it)")


def viewer_ready_js() -> str:
    return (
        "(() => { const c = document.getElementById('the_canvas_id');"
        " const t = document.getElementById('center_text');"
        " return !!c && c.classList.contains('visible') &&"
        " (!t || t.classList.contains('hidden')); })()"
    )


class RrdServer:
    """Serves one .rrd file over HTTP on 127.0.0.1 (a thread of this process), with the CORS
    header the web viewer (on another port) needs; ``done`` is set once it was sent whole."""

    def __init__(self, rrd: Path) -> None:
        self.done = threading.Event()
        data, done = rrd.read_bytes(), self.done
        self.name = rrd.name

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 (http.server's name)
                if urllib.parse.urlsplit(self.path).path != f"/{rrd.name}":
                    self.send_error(404)
                    return
                self.send_response(200)
                self.send_header("Content-Type", "application/octet-stream")
                self.send_header("Content-Length", str(len(data)))
                self.send_header("Access-Control-Allow-Origin", "*")
                self.end_headers()
                self.wfile.write(data)
                done.set()

            def log_message(self, *args) -> None:
                pass

        self.httpd = http.server.ThreadingHTTPServer((HOST, 0), Handler)
        self.url = f"http://{HOST}:{self.httpd.server_address[1]}/{rrd.name}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


def screenshot_viewer(rrd: Path, png: Path, timeout: float = 300.0) -> None:
    # The live sink writes many small chunks; the web viewer (single-threaded WebAssembly,
    # next to a software WebGL) ingests a compacted copy far faster.
    compact = OUT / "live_compact.rrd"
    subprocess.run([str(BIN / "rerun"), "rrd", "optimize", str(rrd), "-o", str(compact)],
                   check=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    grpc_port, web_port = free_port(), free_port()
    viewer = start(
        [str(BIN / "rerun"), "--serve-web", "--bind", HOST, "--port", str(grpc_port),
         "--web-viewer-port", str(web_port), "--hide-welcome-screen"],
        OUT / "rerun_viewer.log",
    )
    log(f"rerun web viewer (pid {viewer.pid}) on http://{HOST}:{web_port}")
    wait_for_port(web_port, viewer, timeout=60)
    server = RrdServer(compact)
    url = (f"http://{HOST}:{web_port}/?url={urllib.parse.quote(server.url, safe='')}"
           "&renderer=webgl")

    profile = Path(tempfile.mkdtemp(prefix="drillriser-chromium-"))
    to_chrome_r, to_chrome_w = os.pipe()
    from_chrome_r, from_chrome_w = os.pipe()
    # Chromium's DevTools pipe is its fd 3 (it reads) and fd 4 (it writes): hand our pipe
    # ends over as fds >= 10 and let bash move them to 3 and 4 just before it execs Chromium.
    child_r = fcntl.fcntl(to_chrome_r, fcntl.F_DUPFD, 10)
    child_w = fcntl.fcntl(from_chrome_w, fcntl.F_DUPFD, 10)
    for fd in (to_chrome_r, from_chrome_w):
        os.close(fd)
    redirect = f'exec "$0" "$@" 3<&{child_r} 4>&{child_w} {child_r}<&- {child_w}>&-'
    cmd = [
        chromium_binary(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
        "--no-first-run", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", f"--user-data-dir={profile}",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        # WebGL on the CPU (SwiftShader): the viewer is WebAssembly + WebGL
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        # no name resolves but 127.0.0.1: the page's web fonts and the like stay unloaded
        "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
        "--hide-scrollbars", "--remote-debugging-pipe", "about:blank",
    ]
    try:
        chrome = start(["/bin/bash", "-c", redirect, *cmd], OUT / "chromium.log",
                       pass_fds=(child_r, child_w))
        os.close(child_r)
        os.close(child_w)
        log(f"headless chromium (pid {chrome.pid}) opens {url}")
        cdp = Cdp(to_chrome_w, from_chrome_r)
        pages = [t for t in cdp.send("Target.getTargets")["targetInfos"] if t["type"] == "page"]
        session = cdp.send("Target.attachToTarget",
                           {"targetId": pages[0]["targetId"], "flatten": True})["sessionId"]
        cdp.send("Emulation.setDeviceMetricsOverride", {
            "width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False,
        }, session)
        cdp.send("Page.navigate", {"url": url}, session)

        t0 = time.monotonic()
        while not (server.done.is_set() and cdp.send(
                "Runtime.evaluate", {"expression": viewer_ready_js(), "returnByValue": True},
                session, timeout=120).get("result", {}).get("value")):
            if time.monotonic() - t0 > timeout:
                raise TimeoutError(f"the viewer did not load within {timeout:.0f} s")
            time.sleep(1.0)
        log(f"viewer running, recording fetched after {time.monotonic() - t0:.0f} s; "
            "waiting until the picture stops changing (it ingests the recording)")

        # The time cursor follows the data in: capture until two pictures 4 s apart are the
        # same (at least 15 s after the start, at most `timeout` after navigating).
        last, shot, t_ready = "", b"", time.monotonic()
        while True:
            time.sleep(4.0)
            shot = base64.b64decode(cdp.send("Page.captureScreenshot", {"format": "png"},
                                             session, timeout=120)["data"])
            digest = hashlib.sha256(shot).hexdigest()
            if digest == last and time.monotonic() - t_ready >= 15:
                break
            last = digest
            if time.monotonic() - t0 > timeout:
                log("the picture still changes; taking the latest")
                break
        log(f"captured {time.monotonic() - t0:.0f} s after opening the page")
        write_png(shot, png)
        try:
            cdp.send("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
    finally:
        for fd in (to_chrome_w, from_chrome_r):
            try:
                os.close(fd)
            except OSError:
                pass
        stop_all()
        server.close()
        shutil.rmtree(profile, ignore_errors=True)


def write_png(data: bytes, png: Path) -> None:
    """Write a PNG, optimised, and downscaled until it is below MAX_PNG_BYTES."""
    from PIL import Image

    img = Image.open(io.BytesIO(data))
    img.load()
    scale = 1.0
    while True:
        out = img if scale == 1.0 else img.resize(
            (round(img.width * scale), round(img.height * scale)), Image.LANCZOS)
        buf = io.BytesIO()
        out.save(buf, format="PNG", optimize=True)
        if buf.tell() < MAX_PNG_BYTES or scale < 0.4:
            break
        scale *= 0.85
    png.parent.mkdir(parents=True, exist_ok=True)
    png.write_bytes(buf.getvalue())


# ---- 3. watch circle ---------------------------------------------------------------------

def watch_circle(png: Path) -> None:
    out = OUT / "watch_circle"
    subprocess.run(
        [str(BIN / "drillriser"), "watch-circle", str(CASE.relative_to(ROOT)), "--out",
         str(out.relative_to(ROOT))],
        cwd=ROOT, env=ros_env(), check=True, stdin=subprocess.DEVNULL,
    )
    figure = out / "figures" / "watch_circle.png"
    if not figure.exists():
        raise FileNotFoundError(f"watch-circle wrote no {figure}")
    write_png(figure.read_bytes(), png)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=50.0,
                        help="seconds the feed moves the vessel in the live run (default 50)")
    parser.add_argument("--skip-live", action="store_true",
                        help="reuse out/screenshots/live.rrd from an earlier run")
    parser.add_argument("--skip-browser", action="store_true",
                        help="no web viewer / Chromium screenshot")
    args = parser.parse_args(argv)

    OUT.mkdir(parents=True, exist_ok=True)
    wrote: list[Path] = []
    t0 = time.monotonic()
    # SIGTERM / SIGHUP end the script through the finally below, like Ctrl-C does
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda signum, _frame: sys.exit(128 + signum))
    try:
        rrd = OUT / "live.rrd" if args.skip_live else live_run(args.duration)
        if not args.skip_browser:
            screenshot_viewer(rrd, IMAGES / "rerun_live.png")
            wrote.append(IMAGES / "rerun_live.png")
        watch_circle(IMAGES / "watch_circle.png")
        wrote.append(IMAGES / "watch_circle.png")
    finally:
        stop_all()
    log(f"done in {time.monotonic() - t0:.0f} s; wrote:")
    for path in wrote:
        from PIL import Image

        with Image.open(path) as img:
            size = f"{img.width}x{img.height}"
        print(f"  {path.relative_to(ROOT)}  {size}, {path.stat().st_size / 1e3:.0f} kB")
    print(f"  {(OUT / 'live.rrd').relative_to(ROOT)}  (the live recording; logs in "
          f"{OUT.relative_to(ROOT)}/)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
