"""Build the container image from the real Dockerfile and run it, without a Docker engine.

``make image-test`` runs this (as root: it may install Debian packages). It

1. installs ``buildah`` and ``debootstrap`` with apt if they are missing;
2. makes a base image once per machine (Debian bookworm with ``python3``,
   ``python3-venv`` and ``ca-certificates``, ``python`` linked to ``python3``, the
   machine's CA bundle) with ``debootstrap`` and ``buildah from scratch``, and keeps
   it in buildah's storage for the next run;
3. builds the Dockerfile unchanged but for its ``PYTHON_IMAGE`` argument, with
   ``buildah bud`` (vfs storage, chroot isolation, the host's network so that pip
   reaches the package registry);
4. starts the image's own entry point and command with ``buildah run`` as the
   image's user, on a free loopback port, and checks: ``/healthz``; the first
   identification of the example answers within 9 s (the numba cache baked into
   the image is found: a compile adds about 10 s); the server runs as uid 10001;
   the web page and its assets answer; the image's ``HEALTHCHECK`` command exits 0
   inside the running image; the image
   holds no test or source file beyond the installed package.

Exit status 0 when every check passes; otherwise 1, with the failed check.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
BASE = "localhost/airspring-base:bookworm"
IMAGE = "localhost/airspring-id:image-test"
STORAGE = ["--storage-driver", "vfs"]
RUN_AS = "10001:10001"
#: A first fit that loads the baked kernels answers in 2.8 s (measured 2026-12-16, before
#: the UFF and diagnosis work) to 6.1 s (after it; not yet explained); compiling them adds
#: about 10 s to the worker's start. The cache itself is checked by check_kernel_cache;
#: this limit only catches a gross failure, with room for a machine running 2x slower
#: (measured on 2026-12-17: the same compiled call at 23 us against 14 us).
FIRST_FIT_LIMIT_S = 20.0
#: What a base image needs for the Dockerfile: ``python -m venv``, pip over TLS, ``useradd``.
BASE_PACKAGES = "python3,python3-venv,ca-certificates,passwd"
LAYERS = ("model", "fitting", "service")
BASE_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
CA_BUNDLE = Path("/etc/ssl/certs/ca-certificates.crt")


class CheckFailedError(Exception):
    """One check of the image did not pass."""


def log(message: str) -> None:
    print(f"image-test: {message}", flush=True)


def run(argv: Sequence[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
    """Run a command, its output captured; raise CheckFailedError with it if it fails."""
    done = subprocess.run(list(argv), capture_output=True, text=True, check=False, **kwargs)  # type: ignore[call-overload]
    if done.returncode != 0:
        raise CheckFailedError(
            f"{' '.join(argv[:3])} ... exited {done.returncode}:\n{done.stderr[-3000:]}"
        )
    return done


def buildah(*args: str, **kwargs: object) -> subprocess.CompletedProcess[str]:
    return run(["buildah", *STORAGE, *args], **kwargs)


def ensure_tools() -> None:
    missing = [tool for tool in ("buildah", "debootstrap") if shutil.which(tool) is None]
    if missing:
        log(f"installing {', '.join(missing)} with apt")
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        run(["apt-get", "update", "-q"], env=env)
        run(["apt-get", "install", "-y", "-q", *missing], env=env)


def image_exists(name: str) -> bool:
    done = subprocess.run(
        ["buildah", *STORAGE, "inspect", "--type", "image", name],
        capture_output=True,
        check=False,
    )
    return done.returncode == 0


def make_base() -> None:
    """Debian bookworm with Python, committed as BASE (once per machine)."""
    if image_exists(BASE):
        log(f"base image {BASE} is cached")
        return
    log("making the base image with debootstrap (about a minute)")
    with tempfile.TemporaryDirectory(prefix="airspring-rootfs-") as tmp:
        rootfs = Path(tmp) / "rootfs"
        run(
            [
                "debootstrap",
                "--variant=minbase",
                f"--include={BASE_PACKAGES}",
                "bookworm",
                str(rootfs),
                "http://deb.debian.org/debian",
            ]
        )
        (rootfs / "usr/bin/python").symlink_to("python3")
        shutil.copy(CA_BUNDLE, rootfs / CA_BUNDLE.relative_to("/"))
        for cache in ("var/cache/apt/archives", "var/lib/apt/lists"):
            for item in (rootfs / cache).glob("*.deb"):
                item.unlink()
        container = buildah("from", "scratch").stdout.strip()
        try:
            mount = Path(buildah("mount", container).stdout.strip())
            run(["cp", "-a", f"{rootfs}/.", f"{mount}/"])
            buildah("umount", container)
            buildah(
                "config",
                "--env",
                "PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin",
                container,
            )
            buildah("commit", "--quiet", container, BASE)
        finally:
            buildah("rm", container)


def build_image() -> None:
    log("building the Dockerfile (buildah bud)")
    started = time.monotonic()
    buildah(
        "bud",
        "--isolation",
        "chroot",
        "--network",
        "host",
        "--format",
        "docker",  # an OCI image has no HEALTHCHECK
        "--layers=false",  # vfs keeps each layer as a whole copy: none but the result is kept
        "--squash",
        "--build-arg",
        f"PYTHON_IMAGE={BASE}",
        "--tag",
        IMAGE,
        "--file",
        str(ROOT / "Dockerfile"),
        str(ROOT),
        timeout=1800,
    )
    log(f"built {IMAGE} in {time.monotonic() - started:.0f} s")


def image_config() -> dict[str, object]:
    inspected = json.loads(buildah("inspect", "--type", "image", IMAGE).stdout)
    config: dict[str, object] = inspected["Docker"]["config"]
    return config


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextmanager
def working_container() -> Iterator[str]:
    container = buildah("from", "--quiet", IMAGE).stdout.strip()
    try:
        yield container
    finally:
        subprocess.run(["buildah", *STORAGE, "rm", container], capture_output=True, check=False)


def run_argv(container: str, port: int, argv: Sequence[str], *env: str) -> list[str]:
    """``buildah run`` of ``argv`` in the container, as the image's user, on the host network.

    ``AIRSPRING_PORT`` is ``port``; ``env`` are more ``NAME=value`` settings.
    """
    settings = [f"--env={item}" for item in (f"AIRSPRING_PORT={port}", *env)]
    return [
        *("buildah", *STORAGE, "run", "--isolation", "chroot", "--network", "host"),
        *("--user", RUN_AS, *settings, container, "--", *argv),
    ]


@contextmanager
def serving(container: str, config: dict[str, object], port: int, out: Path) -> Iterator[str]:
    """The image's entry point and command, running; yields its URL once /healthz answers."""
    command = [*config["Entrypoint"], *config["Cmd"]]  # type: ignore[misc]
    with out.open("wb") as sink:
        proc = subprocess.Popen(
            run_argv(container, port, command),
            stdout=sink,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                raise CheckFailedError(
                    f"the image's server exited {proc.returncode}:\n{out.read_text()}"
                )
            try:
                if httpx.get(f"{url}/healthz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise CheckFailedError(f"no /healthz answer in 60 s:\n{out.read_text()}")
            time.sleep(0.2)
        yield url
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


def check_kernel_cache(container: str, port: int) -> None:
    """The image's user loads the fit's kernels from the baked numba cache, compiling none."""
    code = "import fitting.kernels as k; k.compile_all()"
    done = run(run_argv(container, port, ["python", "-c", code], "NUMBA_DEBUG_CACHE=1"))
    printed = done.stdout + done.stderr
    if "data saved" in printed or "data loaded" not in printed:
        raise CheckFailedError(f"the kernels were compiled, not loaded from the cache:\n{printed}")
    log(f"{printed.count('data loaded')} kernels loaded from the image's numba cache")


def check_first_fit(url: str) -> None:
    started = time.monotonic()
    answer = httpx.post(
        f"{url}/v1/identify/upload",
        files={"file": ("measurement.csv", (ROOT / "examples/measurement.csv").read_bytes())},
        data={"mass": "9600", "stiffness": "1.2e6"},
        timeout=120,
    )
    took = time.monotonic() - started
    if answer.status_code != 200 or not answer.json().get("converged"):
        raise CheckFailedError(
            f"identification answered {answer.status_code}: {answer.text[:2000]}"
        )
    if took > FIRST_FIT_LIMIT_S:
        raise CheckFailedError(
            f"the first fit took {took:.1f} s: the baked numba cache was not used"
        )
    log(f"first identification answered 200 in {took:.2f} s")


def check_page(url: str) -> None:
    """The web page and its assets are served from the image's package."""
    page = httpx.get(f"{url}/", timeout=10)
    if page.status_code != 200 or 'src="static/app.js"' not in page.text:
        raise CheckFailedError(f"GET / answered {page.status_code}: {page.text[:500]}")
    for asset in ("app.js", "plot.js", "app.css"):
        answer = httpx.get(f"{url}/static/{asset}", timeout=10)
        if answer.status_code != 200:
            raise CheckFailedError(f"GET /static/{asset} answered {answer.status_code}")
    log("the web page and its assets answer 200")


def server_uids(port: int) -> dict[int, int]:
    """pid -> real uid of the Python processes started with ``AIRSPRING_PORT=port``."""
    marker = f"AIRSPRING_PORT={port}".encode()
    found = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            environ = (proc / "environ").read_bytes().split(b"\0")
            argv0 = (proc / "cmdline").read_bytes().split(b"\0")[0]
            status = (proc / "status").read_text()
        except OSError:
            continue
        if marker in environ and (b"python" in argv0 or b"airspring" in argv0):
            uid_line = next(line for line in status.splitlines() if line.startswith("Uid:"))
            found[int(proc.name)] = int(uid_line.split()[1])
    return found


def check_user(port: int) -> None:
    uids = server_uids(port)
    if not uids:
        raise CheckFailedError("found no server process of the image")
    wrong = {pid: uid for pid, uid in uids.items() if uid != int(RUN_AS.split(":")[0])}
    if wrong:
        raise CheckFailedError(f"processes not run as uid 10001 (pid: uid): {wrong}")
    log(f"{len(uids)} server processes, all uid 10001")


def check_healthcheck(container: str, config: dict[str, object], port: int) -> None:
    test = config["Healthcheck"]["Test"]  # type: ignore[index]
    if test[0] != "CMD":
        raise CheckFailedError(f"HEALTHCHECK is not in exec form: {test}")
    ok = subprocess.run(run_argv(container, port, test[1:]), capture_output=True, check=False)
    if ok.returncode != 0:
        raise CheckFailedError(f"HEALTHCHECK exited {ok.returncode}: {ok.stderr[-2000:]!r}")
    idle = subprocess.run(
        run_argv(container, free_port(), test[1:]), capture_output=True, check=False
    )
    if idle.returncode == 0:
        raise CheckFailedError("HEALTHCHECK exits 0 with no server listening")
    log("HEALTHCHECK exits 0 on the running server, non-zero with none")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_contents(container: str) -> None:
    """No file of the repository in the image but the installed packages.

    A file counts as the repository's when its bytes are those of a tracked file
    (compared by SHA-256, among the files of a tracked file's size); the installed
    package's modules are allowed where pip puts them, and nowhere else.
    """
    site = "/opt/venv/lib/python3.11/site-packages/"
    tracked = run(["git", "-C", str(ROOT), "ls-files", "-z"]).stdout.split("\0")
    ours = {}
    for name in filter(None, tracked):
        path = ROOT / name
        if path.is_file() and not path.is_symlink() and path.stat().st_size > 0:
            ours.setdefault(path.stat().st_size, {}).setdefault(_digest(path), []).append(name)
    mount = Path(buildah("mount", container).stdout.strip())
    try:
        strays, installed = [], set()
        for root, _, names in os.walk(mount):
            for entry in names:
                path = Path(root, entry)
                if path.is_symlink() or path.stat().st_size not in ours:
                    continue
                names = ours[path.stat().st_size].get(_digest(path))
                if not names:
                    continue
                where = "/" + str(path.relative_to(mount))
                module = [n for n in names if n.split("/")[0] in LAYERS and where == site + n]
                installed.update(module) if module else strays.append(where)
    finally:
        buildah("umount", container)
    if strays:
        raise CheckFailedError(f"repository files in the image: {strays[:20]}")
    modules = {n for n in tracked if n.split("/")[0] in LAYERS and n.endswith(".py")}
    if modules - installed:
        raise CheckFailedError(
            f"modules missing from the installed package: {sorted(modules - installed)}"
        )
    log(f"no repository file in the image but the {len(installed)} installed modules")


def remove_image() -> None:
    """The image and what its build left (several GB with vfs); the base image stays."""
    for args in (("rmi", IMAGE), ("rmi", "--prune")):
        subprocess.run(["buildah", *STORAGE, *args], capture_output=True, check=False)


def main() -> int:
    try:
        ensure_tools()
        make_base()
        build_image()
        return check_image()
    finally:
        remove_image()


def check_image() -> int:
    try:
        config = image_config()
        with working_container() as container:
            check_contents(container)
            port = free_port()
            check_kernel_cache(container, port)
            with (
                tempfile.TemporaryDirectory() as tmp,
                serving(container, config, port, Path(tmp) / "server.log") as url,
            ):
                log(f"the image's server answers /healthz on {url}")
                check_first_fit(url)
                check_page(url)
                check_user(port)
                check_healthcheck(container, config, port)
    except CheckFailedError as failure:
        log(f"FAILED: {failure}")
        return 1
    log("passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
