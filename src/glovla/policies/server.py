"""Serve any policy over openpi's websocket protocol, so openpi clients (and ours) can query it.

Protocol (as openpi's ``WebsocketPolicyServer``): on connect the server sends its metadata map
(msgpack); then each binary frame from the client is a msgpack'd observation, answered with the
policy's result map plus ``server_timing: {"infer_ms": ...}`` (and ``prev_total_ms``, the previous
request's receive-to-send time). When the policy raises, the reply is a text frame holding the
traceback; unlike openpi's server, the connection then stays open and keeps serving.
``GET /healthz`` answers ``200 OK``. Observations may use our keys or openpi's LIBERO example keys
(``observation/image``, ...), which are translated to ours before the policy sees them.

Binds 127.0.0.1 unless told otherwise. Policy specs (``--policy``):

- ``ckpt:PATH`` (or ``vla:PATH``) our small VLA from a checkpoint directory (needs ``glovla[torch]``);
- ``zero``      :class:`ZeroPolicy`, a (10, 7) chunk of zero motion with the gripper open (tests).

Usage::

    glovla serve --policy vla:runs/ck/full --port 8000
    # or, from Python:
    from glovla.policies.server import PolicyServer, ZeroPolicy
    with PolicyServer(ZeroPolicy(), port=0) as server:     # port 0: any free port
        print(server.port)

Needs ``glovla[serve]`` (websockets, msgpack).
"""

from __future__ import annotations

import http
import logging
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from glovla.constants import ACTION_DIM
from glovla.extras import require
from glovla.gripper import LIBERO_OPEN
from glovla.policies.base import BasePolicy, Policy
from glovla.policies.clients.openpi import from_openpi_obs

logger = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8000
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")


class ZeroPolicy(BasePolicy):
    """Zero motion with the gripper open: ``{"actions": (horizon, 7)}``, float32. For tests."""

    def __init__(self, horizon: int = 10):
        if int(horizon) != horizon or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
        self.horizon = int(horizon)

    @property
    def metadata(self) -> dict:
        return {"policy": "zero", "horizon": self.horizon, "action_dim": ACTION_DIM}

    def infer(self, obs: dict) -> dict:
        actions = np.zeros((self.horizon, ACTION_DIM), np.float32)
        actions[:, -1] = LIBERO_OPEN
        return {"actions": actions}


def make_served_policy(spec: str) -> Policy:
    """The policy a ``--policy`` spec names: ``zero``, or any learned-policy spec of
    :mod:`glovla.policies.factory` (``ckpt:PATH``, ``openpi://``, ``gr00t://``, ``lerobot:PATH``;
    a remote one makes this server a relay). Privileged stand-ins need a simulator: not served."""
    if spec.strip() == "zero":
        return ZeroPolicy()
    from glovla.policies.factory import scheme, servable_schemes

    try:
        sch = scheme(spec)
    except ValueError:
        sch = None
    if sch is None or sch.privileged:
        valid = ["zero", *servable_schemes()]
        raise ValueError(f"unknown policy spec {spec!r} to serve; valid: {', '.join(valid)}")
    from glovla.policies.factory import _build

    return _build(spec, None, "full", 0)


class PolicyServer:
    """A websocket policy server around ``policy`` (one ``infer`` at a time, any number of clients).

    Args:
        policy: anything with ``infer(obs) -> dict`` (and ``reset``).
        host: interface to bind; 127.0.0.1 by default (pass 0.0.0.0 to serve the network).
        port: TCP port; 0 picks a free one (read it from :attr:`port` after :meth:`start`).
        metadata: sent to each client on connect; merged over the policy's own ``metadata``
            attribute when it has one. Must be msgpack-serializable.
        translate_obs: rename openpi LIBERO keys (``observation/image``, ...) to ours before
            ``policy.infer``; False hands the policy the observation exactly as received.
    """

    def __init__(self, policy: Policy, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 metadata: dict | None = None, translate_obs: bool = True):
        from glovla.policies import msgpack_numpy

        if not callable(getattr(policy, "infer", None)):
            raise TypeError(f"policy must have an infer(obs) method, got {type(policy).__name__}")
        if int(port) != port or not 0 <= port <= 65535:
            raise ValueError(f"port must be an integer in [0, 65535], got {port!r}")
        self.policy = policy
        self.host = host
        self._requested_port = int(port)
        meta = dict(getattr(policy, "metadata", None) or {})
        meta.update(metadata or {})
        try:
            self._metadata_frame = msgpack_numpy.packb(meta)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"server metadata must be msgpack-serializable: {exc}") from exc
        self.metadata = meta
        self.translate_obs = bool(translate_obs)
        self._lock = threading.Lock()
        self._server = None
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The bound port (the requested one until the server is started)."""
        if self._server is not None:
            return int(self._server.socket.getsockname()[1])
        return self._requested_port

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    @property
    def running(self) -> bool:
        """Whether the background thread of :meth:`start` is serving."""
        return self._thread is not None and self._thread.is_alive()

    def _bind(self) -> None:
        if self._server is not None:
            raise RuntimeError(f"server already running on {self.url}")
        ws_server = require("websockets.sync.server")
        if self.host not in LOOPBACK_HOSTS:
            logger.warning("policy server binds %s: reachable from the network, without authentication", self.host)
        self._server = ws_server.serve(self._handle, self.host, self._requested_port, compression=None,
                                       max_size=None, process_request=_health_check)
        logger.info("policy server listening on %s", self.url)

    def serve_forever(self) -> None:
        """Serve in this thread until interrupted (Ctrl-C) or :meth:`stop` from another thread."""
        self._bind()
        try:
            self._server.serve_forever()
        finally:
            self.stop()

    def start(self) -> int:
        """Serve from a daemon thread; returns the bound port once it accepts connections."""
        self._bind()
        self._thread = threading.Thread(target=self._server.serve_forever, name=f"policy-server:{self.port}",
                                        daemon=True)
        self._thread.start()
        return self.port

    def stop(self, timeout_s: float = 5.0) -> None:
        """Close the listening socket and all connections; wait up to ``timeout_s`` for the thread."""
        server, self._server = self._server, None
        if server is not None:
            server.shutdown()
        thread, self._thread = self._thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout_s)
            if thread.is_alive():
                logger.warning("policy server thread still running after %.1f s", timeout_s)

    def __enter__(self) -> PolicyServer:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- one connection ---------------------------------------------------------------------
    def _reply(self, frame: Any, prev_total_ms: float | None) -> bytes:
        from glovla.policies import msgpack_numpy

        if not isinstance(frame, bytes):
            raise TypeError("expected a binary frame holding a msgpack'd observation, got a text frame")
        obs = msgpack_numpy.unpackb(frame)
        if not isinstance(obs, dict):
            raise TypeError(f"an observation must be a map, got {type(obs).__name__}")
        t0 = time.perf_counter()
        with self._lock:
            result = self.policy.infer(from_openpi_obs(obs) if self.translate_obs else obs)
        infer_ms = (time.perf_counter() - t0) * 1e3
        if not isinstance(result, dict):
            raise TypeError(f"policy.infer returned {type(result).__name__}; expected a dict")
        timing = {"infer_ms": infer_ms}
        if prev_total_ms is not None:
            timing["prev_total_ms"] = prev_total_ms
        return msgpack_numpy.packb({**result, "server_timing": timing})

    def _handle(self, connection) -> None:
        exceptions = require("websockets.exceptions")
        peer = connection.remote_address
        logger.info("connection from %s opened", peer)
        prev_total_ms = None
        try:
            connection.send(self._metadata_frame)
            while True:
                frame = connection.recv()
                t0 = time.perf_counter()
                try:
                    reply: bytes | str = self._reply(frame, prev_total_ms)
                except Exception:  # noqa: BLE001 - any policy error goes back to the client
                    reply = traceback.format_exc()
                    logger.warning("request from %s failed:\n%s", peer, reply)
                connection.send(reply)
                prev_total_ms = (time.perf_counter() - t0) * 1e3
        except exceptions.ConnectionClosed:
            logger.info("connection from %s closed", peer)


def _health_check(connection, request):
    if request.path == "/healthz":
        return connection.respond(http.HTTPStatus.OK, "OK\n")
    return None


def serve(policy: Policy, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, metadata: dict | None = None) -> None:
    """Serve ``policy`` until interrupted (blocking). See :class:`PolicyServer`."""
    PolicyServer(policy, host=host, port=port, metadata=metadata).serve_forever()


@dataclass(frozen=True)
class ServeConfig:
    """What ``glovla serve`` serves, and where.

    Attributes:
        policy: policy spec: zero, or a servable spec of :mod:`glovla.policies.factory`.
        host: interface to bind (127.0.0.1 unless told otherwise).
        port: TCP port (0: any free port).
    """

    policy: str
    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT

    def __post_init__(self):
        if not 0 <= self.port <= 65535:
            raise ValueError(f"port must be in [0, 65535], got {self.port}")


def run_server(cfg: ServeConfig) -> int:
    """Serve ``cfg.policy`` until Ctrl-C; returns an exit code (2: a bad spec or an address that
    cannot be bound)."""
    try:
        policy = make_served_policy(cfg.policy)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    server = PolicyServer(policy, host=cfg.host, port=cfg.port)
    try:
        try:
            server.start()
        except OSError as exc:  # port in use, an address not on this machine, a host that does not resolve
            print(f"error: cannot serve on {cfg.host}:{cfg.port}: {exc.strerror or exc} "
                  f"(is another server listening there, or is --host an address of this machine?)",
                  file=sys.stderr)
            return 2
        print(f"serving {cfg.policy} on {server.url} (Ctrl-C stops)", file=sys.stderr, flush=True)
        while server.running:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0
