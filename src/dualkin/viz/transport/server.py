"""Lifecycle of a meshcat server child process.

meshcat 0.3.2 facts this module is built on (checked against its source and by running it):

* ``meshcat.Visualizer()`` with no ``zmq_url`` starts ``python -m meshcat.servers.zmqserver``
  through ``start_zmq_server_as_subprocess``: ZMQ on the first free port from 6000, HTTP
  on the first free port from 7000 (up to 1000 tries each, no option to pick the HTTP
  port), in a **new session** (``start_new_session=True``) and killed only by an ``atexit``
  hook. A parent killed by a signal therefore leaves the server running, reparented to
  PID 1. ``Visualizer.close()`` raises ``AttributeError`` (``ViewerWindow`` has no
  ``close``).
* A ``capture_image`` request with no browser connected is re-queued by the server every
  0.3 s until a browser connects: the client blocks forever. dualkin never sends it (PNGs
  come from headless Chromium, :mod:`dualkin.viz.transport.png`).

:class:`MeshcatServer` starts ``_meshcat_server.py`` instead: chosen start ports with a
bounded search (or a clear error), a handshake with a timeout, stderr to a log file, and
a watchdog in the child that exits when the parent dies. ``close()``, the context manager,
garbage collection and interpreter exit (``weakref.finalize``) all end the child.
"""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

__all__ = ["DEFAULT_HTTP_PORT", "DEFAULT_ZMQ_PORT", "MeshcatServer", "ServerError"]

#: meshcat 0.3.2's defaults (meshcat.servers.zmqserver)
DEFAULT_ZMQ_PORT = 6000
DEFAULT_HTTP_PORT = 7000

_SCRIPT = Path(__file__).with_name("_meshcat_server.py")


class ServerError(RuntimeError):
    """The meshcat server could not be started or stopped."""


def _terminate(proc: subprocess.Popen, log_path: str | None, timeout: float = 5.0) -> None:
    """End the server child (SIGTERM, then SIGKILL) and remove its log file."""
    try:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout)
    finally:
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        if log_path:
            try:
                os.unlink(log_path)
            except OSError:
                pass


class MeshcatServer:
    """A meshcat ZMQ/WebSocket server in a child process, owned by this object.

    Parameters
    ----------
    zmq_port, http_port:
        First port to try (default meshcat's 6000 / 7000). The first free port among
        ``port_tries`` consecutive candidates is taken; ``port_tries=1`` asks for exactly
        that port and raises :class:`ServerError` naming it when it is busy.
    host:
        Interface to bind (loopback by default).
    start_timeout:
        Seconds to wait for the server's handshake.

    Attributes ``zmq_url``, ``web_url``, ``pid``; ``close()`` ends the process (also on
    ``with`` exit, garbage collection and interpreter exit).
    """

    def __init__(self, zmq_port: int | None = None, http_port: int | None = None, *,
                 host: str = "127.0.0.1", port_tries: int = 100,
                 start_timeout: float = 30.0):
        zmq_port = DEFAULT_ZMQ_PORT if zmq_port is None else int(zmq_port)
        http_port = DEFAULT_HTTP_PORT if http_port is None else int(http_port)
        if port_tries < 1:
            raise ValueError("port_tries must be >= 1")
        for p in (zmq_port, http_port):
            if not 1 <= p <= 65535:
                raise ValueError(f"port {p} out of range")
        fd, self._log_path = tempfile.mkstemp(prefix="dualkin-meshcat-", suffix=".log")
        cmd = [sys.executable, "-u", str(_SCRIPT), "--host", host,
               "--zmq-port", str(zmq_port), "--http-port", str(http_port),
               "--port-tries", str(port_tries), "--parent-pid", str(os.getpid())]
        env = dict(os.environ)
        env.pop("PYTHONSTARTUP", None)
        try:
            # A new session, as meshcat does: Ctrl-C in an interactive parent must not kill
            # the server; the child's parent watchdog and our finalizer end it instead.
            self._proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                          stderr=fd, env=env, start_new_session=True)
        finally:
            os.close(fd)
        self._finalizer = weakref.finalize(self, _terminate, self._proc, self._log_path)
        try:
            info = self._handshake(start_timeout)
        except BaseException:
            self.close()
            raise
        self.zmq_url: str = info["zmq_url"]
        self.web_url: str = info["web_url"]

    # -- start-up -------------------------------------------------------------------------
    def _log_tail(self, n: int = 2000) -> str:
        try:
            return Path(self._log_path).read_text(errors="replace")[-n:].strip()
        except OSError:
            return ""

    def _handshake(self, timeout: float) -> dict[str, str]:
        info: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        buf = b""
        sel = selectors.DefaultSelector()
        sel.register(self._proc.stdout, selectors.EVENT_READ)
        try:
            while True:
                while b"\n" in buf:
                    line, buf = buf.split(b"\n", 1)
                    text = line.decode("utf-8", "replace").strip()
                    key, _, value = text.partition("=")
                    if key == "error":
                        raise ServerError(f"meshcat server did not start: {value}")
                    if text == "ready":
                        if "zmq_url" in info and "web_url" in info:
                            return info
                        raise ServerError(f"meshcat server handshake incomplete: {info}")
                    if key in ("zmq_url", "web_url"):
                        info[key] = value
                left = deadline - time.monotonic()
                if left <= 0:
                    raise ServerError(f"meshcat server did not answer within {timeout:g} s; "
                                      f"log: {self._log_tail() or '(empty)'}")
                if sel.select(min(left, 0.2)):
                    chunk = os.read(self._proc.stdout.fileno(), 65536)
                    if chunk:
                        buf += chunk
                        continue
                if self._proc.poll() is not None and b"\n" not in buf:
                    raise ServerError(
                        f"meshcat server exited with status {self._proc.returncode} before "
                        f"its handshake; log: {self._log_tail() or '(empty)'}")
        finally:
            sel.close()

    # -- state ----------------------------------------------------------------------------
    @property
    def pid(self) -> int:
        return self._proc.pid

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    @property
    def http_port(self) -> int:
        return int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])

    @property
    def zmq_port(self) -> int:
        return int(self.zmq_url.rsplit(":", 1)[1])

    @property
    def log(self) -> str:
        """The server's stderr so far (websocket connections, errors)."""
        return self._log_tail(100_000)

    def close(self) -> None:
        """End the server process (idempotent)."""
        self._finalizer()

    def kill(self) -> None:
        """SIGKILL the server (tests of crash handling); ``close()`` still cleans up."""
        if self.alive:
            os.kill(self._proc.pid, signal.SIGKILL)
            self._proc.wait()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.alive else "stopped"
        url = getattr(self, "web_url", "?")
        return f"<MeshcatServer pid={self._proc.pid} {state} {url}>"
