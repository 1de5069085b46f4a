"""A real ``airspring serve`` in a subprocess, for the tests that need a socket."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest

#: API key of the real server started by the ``server`` fixture.
SERVER_KEY = "test-key-0123456789"
#: Its body size limit [bytes], small so that a too-large body is cheap to send.
SERVER_MAX_UPLOAD = 64 * 1024


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def airspring_command() -> list[str]:
    """How to run the ``airspring`` console script of this environment."""
    script = shutil.which("airspring", path=str(Path(sys.executable).parent))
    if script:
        return [script]
    return [sys.executable, "-c", "from service.cli import main; main()"]


@dataclass(frozen=True)
class Server:
    """A running ``airspring serve``."""

    url: str
    port: int
    key: str
    log: Path
    pid: int

    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.key}"}


@contextmanager
def running_server(
    log: Path,
    settings: Mapping[str, str] | None = None,
    *,
    command: Sequence[str] | None = None,
    cwd: Path | None = None,
) -> Iterator[Server]:
    """Start the server, wait for /healthz (30 s at most), stop it on exit.

    ``settings`` are ``AIRSPRING_*`` variables replacing the defaults of the tests'
    server (an API key, a 64 KiB body limit, one worker). ``command`` is the
    ``airspring`` to run (this environment's by default), in folder ``cwd``.
    """
    port = free_port()
    env = dict(os.environ)
    env.update(
        AIRSPRING_API_KEYS=SERVER_KEY,
        AIRSPRING_MAX_UPLOAD_BYTES=str(SERVER_MAX_UPLOAD),
        AIRSPRING_WORKERS="1",
        AIRSPRING_DATABASE_URL=f"sqlite:///{log.parent / f'store-{port}.db'}",
    )
    env.update(settings or {})
    argv = [*(command or airspring_command()), "serve", "--host", "127.0.0.1", "--port", str(port)]
    with log.open("wb") as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=env, cwd=cwd)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 30.0
        while True:
            if proc.poll() is not None:
                pytest.fail(f"the server exited with {proc.returncode}:\n{log.read_text()}")
            try:
                if httpx.get(f"{url}/healthz", timeout=1.0).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"the server did not answer /healthz in 30 s:\n{log.read_text()}")
            time.sleep(0.1)
        yield Server(url=url, port=port, key=env["AIRSPRING_API_KEYS"], log=log, pid=proc.pid)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
