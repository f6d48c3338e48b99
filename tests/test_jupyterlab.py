"""JupyterLab as a user meets it: a real ``jupyter lab`` from the project's environment, driven over its REST API.

The server runs on 127.0.0.1, on a free port, with a token; the test lists the kernelspecs and the
notebooks, starts the project kernel, runs the tutorial's first cells over the kernel's websocket,
and shuts everything down, within a time bound.
"""

import asyncio
import json
import os
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
import uuid

import jupytext
import pytest

from shadowrl.notebooks import KERNEL, NOTEBOOK_DIR

ROOT = os.path.dirname(NOTEBOOK_DIR)
JUPYTER = os.path.join(os.path.dirname(sys.executable), "jupyter")
START_TIMEOUT_S = 90


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, tmp_path):
        self.port, self.token = _free_port(), secrets.token_hex(16)
        self.base = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"), "JUPYTER_CONFIG_DIR": str(tmp_path / "config")}
        self.log = open(tmp_path / "server.log", "w")
        self.proc = subprocess.Popen(
            [
                JUPYTER,
                "lab",
                "--no-browser",
                "--ServerApp.ip=127.0.0.1",
                f"--ServerApp.port={self.port}",
                "--ServerApp.port_retries=0",
                f"--IdentityProvider.token={self.token}",
                f"--ServerApp.root_dir={ROOT}",
                *(["--allow-root"] if os.geteuid() == 0 else []),
            ],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            env=env,
            cwd=ROOT,
        )

    def request(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method, headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(req, timeout=30) as resp:
            raw = resp.read()
            return resp.status, (json.loads(raw) if raw and resp.headers.get_content_type() == "application/json" else raw)

    def wait_ready(self) -> None:
        deadline = time.time() + START_TIMEOUT_S
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with {self.proc.returncode}")
            try:
                if self.request("GET", "/api/status")[0] == 200:
                    return
            except OSError:
                time.sleep(0.5)
        raise TimeoutError(f"jupyter lab did not answer within {START_TIMEOUT_S} s")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.log.close()


async def _execute(ws_url: str, code: str, timeout: float = 120) -> list[dict]:
    """Send one execute_request over the kernel's websocket; return every message of its reply, up to idle."""
    from tornado.websocket import websocket_connect

    conn = await websocket_connect(ws_url)
    msg_id = uuid.uuid4().hex
    conn.write_message(
        json.dumps(
            {
                "header": {"msg_id": msg_id, "username": "test", "session": uuid.uuid4().hex, "msg_type": "execute_request", "version": "5.3"},
                "parent_header": {},
                "metadata": {},
                "channel": "shell",
                "buffers": [],
                "content": {
                    "code": code,
                    "silent": False,
                    "store_history": True,
                    "user_expressions": {},
                    "allow_stdin": False,
                    "stop_on_error": True,
                },
            }
        )
    )
    replies, done_reply, done_idle = [], False, False
    deadline = time.time() + timeout
    while not (done_reply and done_idle):
        raw = await asyncio.wait_for(conn.read_message(), timeout=max(1.0, deadline - time.time()))
        assert raw is not None, "kernel websocket closed"
        msg = json.loads(raw)
        if msg.get("parent_header", {}).get("msg_id") != msg_id:
            continue
        replies.append(msg)
        done_reply |= msg["msg_type"] == "execute_reply"
        done_idle |= msg["msg_type"] == "status" and msg["content"].get("execution_state") == "idle"
    conn.close()
    return replies


@pytest.mark.timeout(300)
def test_jupyterlab_serves_the_kernel_the_notebooks_and_runs_the_tutorial(tmp_path):
    if not os.path.exists(JUPYTER):
        pytest.skip(f"no jupyter in {os.path.dirname(JUPYTER)} (make venv installs it)")
    server = Server(tmp_path)
    try:
        server.wait_ready()
        status, specs = server.request("GET", "/api/kernelspecs")
        assert status == 200 and KERNEL in specs["kernelspecs"], sorted(specs["kernelspecs"])
        status, listing = server.request("GET", "/api/contents/notebooks")
        served = {item["name"] for item in listing["content"]}
        expected = {f for f in os.listdir(NOTEBOOK_DIR) if f.endswith(".ipynb")}
        assert expected <= served, sorted(expected - served)
        assert server.request("GET", "/lab")[0] == 200  # the JupyterLab page itself
        status, kernel = server.request("POST", "/api/kernels", {"name": KERNEL})
        assert status == 201 and kernel["name"] == KERNEL
        ws_url = f"ws://127.0.0.1:{server.port}/api/kernels/{kernel['id']}/channels?token={server.token}"
        cells = [c.source for c in jupytext.read(os.path.join(NOTEBOOK_DIR, "00_tutorial.ipynb")).cells if c.cell_type == "code"]
        for code in cells[:2]:  # the parameters cell, then the import cell
            replies = asyncio.run(_execute(ws_url, code))
            reply = next(m for m in replies if m["msg_type"] == "execute_reply")
            errors = [m["content"] for m in replies if m["msg_type"] == "error"]
            assert reply["content"]["status"] == "ok", errors
        replies = asyncio.run(_execute(ws_url, "import shadowrl, sys; print(shadowrl.__file__, sys.executable)"))
        out = "".join(m["content"].get("text", "") for m in replies if m["msg_type"] == "stream")
        assert os.path.join(ROOT, "shadowrl") in out and sys.prefix in out, out  # the project's own code and .venv
        assert server.request("DELETE", f"/api/kernels/{kernel['id']}")[0] == 204
        assert server.request("GET", "/api/kernels")[1] == []
    finally:
        server.stop()
    assert server.proc.returncode is not None
