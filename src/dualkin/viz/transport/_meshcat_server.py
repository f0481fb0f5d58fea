"""The meshcat server process started by :class:`dualkin.viz.transport.server.MeshcatServer`.

Run as a script (by file path, so the child never imports the ``dualkin`` package):

    python -u _meshcat_server.py --host 127.0.0.1 --zmq-port 6000 --http-port 7000 \
        --port-tries 100 --parent-pid 1234

It serves meshcat 0.3.2's ``ZMQWebSocketBridge`` with two changes: the first free ZMQ and
HTTP ports at or after the requested ones are taken (``--port-tries`` candidates each, a
clear error otherwise), and the process ends by itself when its parent dies (meshcat's own
``start_zmq_server_as_subprocess`` starts the server in a new session and only kills it from
an ``atexit`` hook, so a killed parent leaves the server running forever).

Handshake on stdout, one line each: ``zmq_url=...``, ``web_url=...`` then ``ready``; or a
single ``error=...`` line and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys


def _first_free(bind, start: int, tries: int, what: str):
    import zmq

    errors = []
    for port in range(start, start + tries):
        try:
            return bind(port), port
        except (OSError, zmq.error.ZMQError) as exc:
            errors.append(f"{port}: {exc}")
    last = start + tries - 1
    span = f"port {start}" if tries == 1 else f"ports {start}..{last}"
    raise RuntimeError(f"no free {what} port: {span} all in use ({errors[-1]})")


def _drop_script_dir() -> None:
    # run by path, Python puts this directory first on sys.path: its modules (geometry,
    # animation, testing, ...) must not shadow anything meshcat or tornado import
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != here]


def main(argv=None) -> int:
    _drop_script_dir()
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--zmq-port", type=int, default=6000)
    ap.add_argument("--http-port", type=int, default=7000)
    ap.add_argument("--port-tries", type=int, default=100)
    ap.add_argument("--parent-pid", type=int, default=None)
    ap.add_argument("--watch-interval", type=float, default=0.5)
    args = ap.parse_args(argv)

    try:
        import tornado.ioloop
        import zmq
        from meshcat.servers.tree import SceneTree
        from meshcat.servers.zmqserver import ZMQWebSocketBridge
        from zmq.eventloop.zmqstream import ZMQStream
    except ImportError as exc:  # pragma: no cover - depends on the environment
        print(f"error=cannot import meshcat's server ({exc}); pip install 'meshcat>=0.3,<0.4'",
              flush=True)
        return 2

    class Bridge(ZMQWebSocketBridge):
        """meshcat's bridge with port selection done here (its __init__ is not reused)."""

        def __init__(self, host: str, zmq_port: int, http_port: int, tries: int):
            self.host = host
            self.websocket_pool = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.tree = SceneTree()

            def bind_zmq(port):
                sock = self.context.socket(zmq.REP)
                url = f"tcp://{host}:{port}"
                try:
                    sock.bind(url)
                except zmq.error.ZMQError:
                    sock.close(linger=0)
                    raise
                return sock, url

            (self.zmq_socket, self.zmq_url), _ = _first_free(bind_zmq, zmq_port, tries, "ZMQ")
            self.zmq_stream = ZMQStream(self.zmq_socket)
            self.zmq_stream.on_recv(self.handle_zmq)
            _, self.fileserver_port = _first_free(self.app.listen, http_port, tries, "HTTP")
            self.web_url = f"http://{host}:{self.fileserver_port}/static/"

    try:
        bridge = Bridge(args.host, args.zmq_port, args.http_port, args.port_tries)
    except Exception as exc:
        print(f"error={exc}", flush=True)
        return 2

    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    print("ready", flush=True)
    # The parent stops reading stdout after the handshake: anything the bridge prints later
    # (it prints on errors) goes to stderr, which the parent sends to a log file.
    sys.stdout = sys.stderr

    parent = args.parent_pid
    if parent is not None:
        def watch():
            # reparented (to init or a subreaper) once the parent is gone
            if os.getppid() != parent:
                print("parent process gone; meshcat server exiting", file=sys.stderr)
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(watch, 1000 * args.watch_interval).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
