"""Helpers for the tests that hand semisharp's glTF output to other programs: the Khronos glTF
validator (npm ``gltf-validator``) and three.js (npm ``three``) in headless Chromium.

``./dev test`` installs the npm packages into ``.cache/npm`` (SEMISHARP_NPM_MODULES names another
``node_modules`` folder) and, as root, Debian's ``chromium``.  Where node, the packages or chromium
are missing, ``require_*`` skip the test and say what to install.
"""

from __future__ import annotations

import http.server
import json
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
JS = Path(__file__).resolve().parents[1] / "js"
INSTALL = "run ./dev test, which installs them (npm packages into .cache/npm; chromium with apt as root)"


def node_modules() -> Path:
    return Path(os.environ.get("SEMISHARP_NPM_MODULES") or REPO / ".cache" / "npm" / "node_modules")


def require_node() -> str:
    node = shutil.which("node")
    if node is None:
        pytest.skip(f"node (Node.js) is not installed: {INSTALL}")
    return node


def require_package(name: str) -> Path:
    path = node_modules() / name
    if not (path / "package.json").is_file():
        pytest.skip(f"the npm package {name} is not installed in {node_modules()}: {INSTALL}")
    return path


def require_chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    pytest.skip(f"chromium is not installed: {INSTALL} (Debian: apt-get install chromium)")


# --------------------------------------------------------------------------------------------
# the glTF validator

def validate_gltf(*files) -> list[dict]:
    """The validator's report of each file: {file, errors, warnings, infos, hints, messages}."""
    node = require_node()
    require_package("gltf-validator")
    env = {**os.environ, "NODE_PATH": str(node_modules())}
    proc = subprocess.run([node, str(JS / "validate_gltf.cjs"), *map(str, files)], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


# --------------------------------------------------------------------------------------------
# three.js in headless Chromium

class _Handler(http.server.BaseHTTPRequestHandler):
    """GET: the page, its script, three's modules, the model and the parameters; POST /result or
    /error: what the page sends back."""

    routes: dict = {}
    done: threading.Event
    answer: dict

    def do_GET(self):   # noqa: N802 (http.server's name)
        path = self.path.split("?", 1)[0]
        if path.startswith("/node_modules/"):
            file = node_modules() / path[len("/node_modules/"):]
            base = node_modules().resolve()
            if not file.resolve().is_relative_to(base):
                return self.send_error(403)
            body = file.read_bytes() if file.is_file() else None
        else:
            body = self.routes.get(path)
        if body is None:
            return self.send_error(404)
        kind = {".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript",
                ".json": "application/json", ".glb": "model/gltf-binary"}.get(Path(path).suffix, "application/octet-stream")
        self.send_response(200)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def do_POST(self):   # noqa: N802
        length = int(self.headers.get("Content-Length") or 0)
        body = self.rfile.read(length)
        self.send_response(204)
        self.end_headers()
        self.answer[self.path] = body
        self.done.set()

    def log_message(self, *args):   # quiet
        pass


def render_in_three(glb: bytes, params: dict, timeout: float = 60.0) -> np.ndarray:
    """(h, w, 3) uint8: ``glb`` drawn by three.js (tests/js/render_gltf.mjs) in headless Chromium,
    served from 127.0.0.1 by a server of this process; ``params`` as that script reads them."""
    chromium = require_chromium()
    require_package("three")
    from viewer.gpu.png import read_png

    done, answer = threading.Event(), {}
    routes = {"/render_gltf.html": (JS / "render_gltf.html").read_bytes(),
              "/render_gltf.mjs": (JS / "render_gltf.mjs").read_bytes(),
              "/params.json": json.dumps(params).encode(), "/model.glb": bytes(glb)}
    handler = type("Handler", (_Handler,), {"routes": routes, "done": done, "answer": answer})
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    w, h = params["size"]
    with tempfile.TemporaryDirectory() as profile:
        cmd = [chromium, "--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
               "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", f"--user-data-dir={profile}",
               "--no-first-run", "--no-default-browser-check", "--disable-extensions",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               f"--window-size={w},{h}", f"http://127.0.0.1:{server.server_address[1]}/render_gltf.html"]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            start = time.monotonic()
            while not done.wait(0.1):
                if proc.poll() is not None:
                    raise AssertionError(f"chromium exited ({proc.returncode}): {proc.stderr.read()[-2000:]!r}")
                if time.monotonic() - start > timeout:
                    raise AssertionError(f"three.js sent no picture within {timeout:g} s")
        finally:
            _stop(proc)
            server.shutdown()
            server.server_close()
    if "/error" in answer:
        raise AssertionError(f"three.js: {answer['/error'].decode(errors='replace')}")
    with tempfile.NamedTemporaryFile(suffix=".png") as f:
        f.write(answer["/result"])
        f.flush()
        return read_png(f.name)


def _stop(proc: subprocess.Popen) -> None:
    """End the chromium this helper started: its process group (start_new_session), by its id."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=10)
    if proc.stderr:
        proc.stderr.close()
