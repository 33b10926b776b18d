"""The live viewer: meshcat's server in a child process, bound to 127.0.0.1 only, and
real-time playback on it.

:class:`LiveViewer` starts the child (``python -m fsjf.viz``, which runs
:func:`serve_loopback`) and terminates it in :meth:`LiveViewer.close` (also run at exit);
the child also exits by itself when its parent dies.  :func:`play` sends the frames.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import select
import subprocess
import sys
import tempfile
import time

import numpy as np

from fsjf.viz.replay_data import ReplayData
from fsjf.viz.scene import ArmScene, ViewerError


class LiveViewer:
    """meshcat's server on 127.0.0.1 in a child process, and a ``meshcat.Visualizer`` on it.

    Use as a context manager (or call :meth:`close`; it also runs at interpreter exit).
    ``timeout_s`` bounds every request to the server, so a dead server raises
    :class:`ViewerError` instead of hanging.
    """

    def __init__(self, timeout_s: float = 20.0):
        import meshcat
        import zmq

        self._zmq = zmq
        self.timeout_s = float(timeout_s)
        self._stderr = tempfile.TemporaryFile()  # unlinked already; read only if the server fails
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "fsjf.viz"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,  # Ctrl-C goes to us; we stop the server ourselves
        )
        atexit.register(self.close)
        try:
            lines = self._read_urls()
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.vis = meshcat.Visualizer(zmq_url=lines["zmq_url"])
            self._configure_socket()
        except BaseException:
            self.close()
            raise
        self.url: str = self.vis.url()

    def _read_urls(self) -> dict[str, str]:
        """The server's ``zmq_url=`` and ``web_url=`` lines (raw reads: nothing left in a buffer)."""
        found: dict[str, str] = {}
        deadline = time.monotonic() + self.timeout_s
        fd, pending = self._proc.stdout.fileno(), b""
        while len(found) < 2:
            if b"\n" in pending:
                line, pending = pending.split(b"\n", 1)
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    found[key] = value
                continue
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(fd, 4096) if ready else b""
            if not chunk:  # timeout, or the server exited
                self._stderr.seek(0)
                lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines() or ["no output"]
                raise ViewerError(
                    f"the meshcat server did not start (exit status {self._proc.poll()}): {lines[-1][:200]}"
                )
            pending += chunk
        return found

    def _configure_socket(self) -> None:
        socket = self.vis.window.zmq_socket
        socket.setsockopt(self._zmq.RCVTIMEO, int(1000 * self.timeout_s))
        socket.setsockopt(self._zmq.LINGER, 0)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return self._proc.pid

    @property
    def port(self) -> int:
        """TCP port of the web page (on 127.0.0.1)."""
        return int(self.url.split(":")[2].split("/")[0])

    @contextlib.contextmanager
    def answering(self):
        """Context in which a server that stops answering raises :class:`ViewerError`."""
        try:
            yield self.vis
        except self._zmq.Again as exc:
            raise ViewerError(f"the meshcat server (pid {self.pid}) stopped answering") from exc

    def wait_for_browser(self, timeout_s: float | None = None) -> bool:
        """Block until a browser shows the page (True), or ``timeout_s`` passes (False).

        Polls, so Ctrl-C interrupts it.
        """
        socket = self.vis.window.zmq_socket
        socket.send(b"wait")
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not socket.poll(100):
            if deadline is not None and time.monotonic() > deadline:
                socket.close(linger=0)
                self.vis.window.connect_zmq()
                self._configure_socket()
                return False
        socket.recv()
        return True

    def close(self) -> None:
        """Stop the server and wait for it; safe to call twice."""
        atexit.unregister(self.close)
        vis = getattr(self, "vis", None)
        if vis is not None:
            vis.window.zmq_socket.close(linger=0)
        proc = self._proc
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
        self._stderr.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def play(
    viewer: LiveViewer,
    scene: ArmScene,
    replay: ReplayData,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    loop: bool = False,
) -> int:
    """Play ``replay`` in real time (times ``speed``) on a live viewer; returns frames sent.

    Shows the newest sample whose time has come, at most ``fps`` times per second, so a
    slow link skips frames rather than falling behind.  With ``loop``, starts over until
    interrupted.
    """
    t, q = replay.t, replay.q
    sent, last = 0, -1
    start = time.monotonic()
    with viewer.answering():
        while True:
            now = time.monotonic()
            sim_t = t[0] + (now - start) * speed
            k = int(np.searchsorted(t, sim_t, side="right")) - 1
            if k != last:
                scene.show(viewer.vis, q[min(k, len(t) - 1)])
                sent, last = sent + 1, k
            if k >= len(t) - 1:
                if not loop:
                    return sent
                time.sleep(1.0 / fps)  # hold the last frame for one frame, then start over
                start, last = time.monotonic(), -1
                continue
            time.sleep(max(0.0, 1.0 / fps - (time.monotonic() - now)))


# -- the server child process (python -m fsjf.viz) --------------------------------------------
def serve_loopback() -> None:
    """Run meshcat's ZMQ/websocket bridge with its web server on 127.0.0.1 only.

    Prints ``zmq_url=...`` and ``web_url=...`` lines, then serves until terminated or until
    its parent process dies.
    """
    import tornado.ioloop
    import tornado.web
    from meshcat.servers import zmqserver

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port, address=None, **kwargs):  # meshcat would listen on every interface
            return super().listen(port, address="127.0.0.1", **kwargs)

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            return LoopbackApplication(
                [
                    (
                        r"/static/(.*)",
                        zmqserver.StaticFileHandlerNoCache,
                        {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                    ),
                    (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
                ]
            )

        def wait_for_websockets(self):
            # meshcat answers "wait" with a direct socket send from a timer callback; the
            # ZMQStream then misses the next request's edge-triggered wake-up and the server
            # stops answering.  Replying through the stream keeps it in step.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

    parent = os.getppid()
    bridge = LoopbackBridge(host="127.0.0.1")
    print(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}", flush=True)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # nobody reads our stdout from now on: never block on a full pipe

    def watch_parent():
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 250).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
