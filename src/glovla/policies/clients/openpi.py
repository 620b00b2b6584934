"""A client for openpi's websocket policy servers (and :mod:`glovla.policies.server`).

The protocol (openpi ``packages/openpi-client`` and ``src/openpi/serving``): the client opens a
websocket; the server first sends its metadata (a msgpack map); then every binary frame the client
sends is a msgpack'd observation, answered by one binary frame holding the result map
(``{"actions": (H, D), "server_timing": {"infer_ms": ...}, ...}``) or, on a server-side exception,
by one text frame holding the traceback. Arrays use :mod:`glovla.policies.msgpack_numpy`.

Observations follow openpi's LIBERO example (``examples/libero/main.py``)::

    "observation/image"        (S, S, 3) uint8, agentview, rotated 180 deg, resized with padding
    "observation/wrist_image"  (S, S, 3) uint8, eye-in-hand, same
    "observation/state"        (8,) float: eef position (m), eef axis-angle (rad), finger qpos (m)
    "prompt"                   str

Our observation images are already rotated like openpi's, so they are only resized (S = 224).

Usage::

    policy = OpenPIClientPolicy("127.0.0.1", 8000, expect_horizon=10)
    chunk = policy.infer(obs)["actions"]    # (H, 7), LIBERO OSC_POSE, gripper -1 open / +1 close

Needs ``glovla[serve]`` (websockets, msgpack); openpi-client itself is not required.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from glovla import constants as K
from glovla.constants import ACTION_DIM
from glovla.extras import require
from glovla.policies.base import BasePolicy, check_actions, clip_to_action_range
from glovla.policies.clients import PolicyConnectionError, RemotePolicyError, backoff_delay, check_retry_args

logger = logging.getLogger(__name__)

OPENPI_IMAGE = "observation/image"
OPENPI_WRIST_IMAGE = "observation/wrist_image"
OPENPI_STATE = "observation/state"
OPENPI_PROMPT = "prompt"
#: our observation key -> openpi LIBERO example key
OPENPI_KEYS = {K.IMAGE: OPENPI_IMAGE, K.WRIST_IMAGE: OPENPI_WRIST_IMAGE, K.STATE: OPENPI_STATE,
               K.PROMPT: OPENPI_PROMPT}
STATE_DIM = 8
#: metadata keys a server may use to announce its action horizon
HORIZON_KEYS = ("action_horizon", "horizon")


def resize_with_pad(image: np.ndarray, size: int) -> np.ndarray:
    """Fit an (H, W, 3) uint8 image into (size, size, 3) without distortion, zero-padding the rest.

    The semantics of ``tf.image.resize_with_pad`` as openpi's ``image_tools.resize_with_pad``
    implements them with PIL (bilinear): scale by ``max(H, W) / size``, truncate the new sizes to
    integers, center the result with the padding split toward the bottom/right.
    """
    from PIL import Image

    img = np.asarray(image)
    if img.ndim != 3 or img.shape[-1] != 3 or img.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 image, got shape {img.shape} dtype {img.dtype}")
    h, w = img.shape[:2]
    if (h, w) == (size, size):
        return img
    ratio = max(w / size, h / size)
    new_h, new_w = int(h / ratio), int(w / ratio)
    resized = np.asarray(Image.fromarray(img).resize((new_w, new_h), resample=Image.BILINEAR))
    out = np.zeros((size, size, 3), np.uint8)
    top, left = max(0, int((size - new_h) / 2)), max(0, int((size - new_w) / 2))
    out[top:top + new_h, left:left + new_w] = resized
    return out


def to_openpi_obs(obs: dict, image_size: int = K.OPENPI_IMAGE_SIZE) -> dict[str, Any]:
    """Our observation dict -> openpi's LIBERO example request (see the module docstring)."""
    missing = [k for k in OPENPI_KEYS if k not in obs]
    if missing:
        raise KeyError(f"openpi client needs observation keys {missing}; got {sorted(obs)}")
    state = np.asarray(obs[K.STATE], dtype=np.float64)
    if state.shape != (STATE_DIM,):
        raise ValueError(f"observation {K.STATE!r} must have shape ({STATE_DIM},), got {state.shape}")
    return {OPENPI_IMAGE: resize_with_pad(obs[K.IMAGE], image_size),
            OPENPI_WRIST_IMAGE: resize_with_pad(obs[K.WRIST_IMAGE], image_size),
            OPENPI_STATE: state,
            OPENPI_PROMPT: str(obs[K.PROMPT])}


def from_openpi_obs(obs: dict) -> dict[str, Any]:
    """openpi LIBERO request -> our observation keys; a dict without openpi keys passes unchanged."""
    if not any(k in obs for k in OPENPI_KEYS.values()):
        return obs
    out = {k: v for k, v in obs.items() if k not in OPENPI_KEYS.values()}
    for ours, theirs in OPENPI_KEYS.items():
        if theirs in obs:
            out[ours] = obs[theirs]
    return out


def actions_from_reply(reply: Any, who: str, expect_horizon: int | None = None) -> np.ndarray:
    """The ``actions`` of a server reply as (H, 7) float64: first 7 dims, checked finite, clipped
    to [-1, 1] (:func:`~glovla.policies.base.clip_to_action_range`)."""
    if not isinstance(reply, dict) or "actions" not in reply:
        keys = sorted(reply) if isinstance(reply, dict) else type(reply).__name__
        raise ValueError(f"{who} replied without 'actions' (got {keys})")
    a = np.asarray(reply["actions"])
    if a.ndim == 1:
        a = a[None]
    if a.ndim != 2 or a.shape[1] < ACTION_DIM or not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"{who} returned actions of shape {a.shape} dtype {a.dtype}; "
                         f"expected (H, D) numbers with D >= {ACTION_DIM}")
    a = clip_to_action_range(check_actions(a[:, :ACTION_DIM], who=who))
    if expect_horizon is not None and a.shape[0] != expect_horizon:
        raise ValueError(f"{who} returned a chunk of {a.shape[0]} actions; expected horizon {expect_horizon}")
    return a


class OpenPIClientPolicy(BasePolicy):
    """Our policy interface over an openpi websocket server.

    Args:
        host, port: the server (``ws://host:port``); a ``host`` starting with ``ws`` is a full URI.
        connect_timeout_s: limit for the TCP + websocket handshake + metadata frame, s.
        request_timeout_s: limit for one reply, s. A timed-out connection is dropped (a late reply
            would answer the wrong request) and the request retried on a new one.
        retries: extra attempts after a failed connect/send/receive (0 = one attempt).
        backoff_s: sleep before retry k is ``backoff_s * 2**k`` (capped at 10 s).
        image_size: side S of the square images sent, px. ``None``: the size the server announces
            in its metadata (``image_size``, as ``glovla serve`` does), else 224 (openpi's LIBERO
            example).
        expect_horizon: if set, the chunk length H the server must return (and announce in its
            metadata under ``action_horizon`` or ``horizon``, when it announces one).
        api_key: sent as ``Authorization: Api-Key <key>`` like openpi-client does; None sends none.

    The connection opens on first use (or :meth:`connect`). :meth:`reset` does nothing on the
    server: openpi's protocol has no reset message and its servers are stateless between requests.
    """

    def __init__(self, host: str = "127.0.0.1", port: int | None = 8000, connect_timeout_s: float = 10.0,
                 request_timeout_s: float = 30.0, retries: int = 3, backoff_s: float = 0.5,
                 image_size: int | None = None, expect_horizon: int | None = None, api_key: str | None = None):
        check_retry_args(retries, backoff_s)
        if not connect_timeout_s > 0 or not request_timeout_s > 0:
            raise ValueError(f"timeouts must be > 0 s, got connect {connect_timeout_s!r}, "
                             f"request {request_timeout_s!r}")
        if image_size is not None and (int(image_size) != image_size or image_size < 1):
            raise ValueError(f"image_size must be a positive integer (px), got {image_size!r}")
        if expect_horizon is not None and (int(expect_horizon) != expect_horizon or expect_horizon < 1):
            raise ValueError(f"expect_horizon must be None or an integer >= 1, got {expect_horizon!r}")
        self.uri = host if host.startswith("ws") else f"ws://{host}"
        if port is not None and not host.startswith("ws"):
            self.uri += f":{int(port)}"
        self.connect_timeout_s = float(connect_timeout_s)
        self.request_timeout_s = float(request_timeout_s)
        self.retries = int(retries)
        self.backoff_s = float(backoff_s)
        self._image_size = None if image_size is None else int(image_size)
        self.expect_horizon = expect_horizon
        self.api_key = api_key
        self._ws = None
        self._metadata: dict | None = None
        self._who = f"openpi server at {self.uri}"

    @property
    def image_size(self) -> int:
        """Side of the images sent, px: as given, else the server's ``image_size``, else 224."""
        if self._image_size is not None:
            return self._image_size
        announced = (self._metadata or {}).get("image_size")
        if isinstance(announced, int) and not isinstance(announced, bool) and announced > 0:
            return announced
        return K.OPENPI_IMAGE_SIZE

    # -- connection -------------------------------------------------------------------------
    @property
    def metadata(self) -> dict:
        """The server's metadata (connects if needed)."""
        self.connect()
        return dict(self._metadata or {})

    def connect(self) -> dict:
        """Open the connection (with retries) and return the server metadata."""
        self._with_retries(None)
        return dict(self._metadata or {})

    def _open(self) -> None:
        from glovla.policies import msgpack_numpy

        client = require("websockets.sync.client")
        headers = {"Authorization": f"Api-Key {self.api_key}"} if self.api_key else None
        ws = client.connect(self.uri, open_timeout=self.connect_timeout_s, close_timeout=1.0,
                            compression=None, max_size=None, additional_headers=headers)
        # We own the connection's lifetime (closed in close()); entering it as a context manager
        # is what websockets >= 17.1 asks of a connection kept open across calls.
        ws.__enter__()
        try:
            first = ws.recv(timeout=self.connect_timeout_s)
        except BaseException:
            ws.close()
            raise
        try:
            metadata = msgpack_numpy.unpackb(first) if isinstance(first, bytes) else first
        except Exception:  # noqa: BLE001 - any decoder error: not an openpi server's greeting
            metadata = first
        if not isinstance(metadata, dict):
            ws.close()
            raise ValueError(f"{self._who} sent {type(metadata).__name__} as metadata; expected a map. "
                             f"Is this an openpi policy server?")
        announced = next((metadata[k] for k in HORIZON_KEYS if k in metadata), None)
        if self.expect_horizon is not None and announced is not None and announced != self.expect_horizon:
            ws.close()
            raise ValueError(f"{self._who} announces horizon {announced}; expected {self.expect_horizon}")
        self._ws, self._metadata = ws, metadata
        logger.info("connected to %s, metadata keys %s", self.uri, sorted(metadata))

    def close(self) -> None:
        """Close the connection (a later :meth:`infer` reconnects)."""
        ws, self._ws = self._ws, None
        if ws is not None:
            try:
                ws.close()
            except Exception:  # noqa: BLE001 - closing a broken connection
                pass

    def _with_retries(self, request: Callable[[Any], Any] | None) -> Any:
        """Connect if needed, then run ``request(connection)`` (None: only connect), with retries."""
        exc_types = self._transport_errors()
        last: BaseException | None = None
        for attempt in range(self.retries + 1):
            try:
                if self._ws is None:
                    self._open()
                return None if request is None else request(self._ws)
            except exc_types as exc:
                last = exc
                self.close()
                logger.warning("%s: attempt %d/%d failed: %r", self._who, attempt + 1, self.retries + 1, exc)
                if attempt < self.retries:
                    time.sleep(backoff_delay(attempt, self.backoff_s))
        raise PolicyConnectionError(f"{self._who} unreachable or not answering after {self.retries + 1} "
                                    f"attempt(s): {last!r}") from last

    @staticmethod
    def _transport_errors() -> tuple[type[BaseException], ...]:
        exceptions = require("websockets.exceptions")
        # TimeoutError and ConnectionError are OSErrors; InvalidHandshake etc. are WebSocketExceptions.
        return (OSError, exceptions.WebSocketException, EOFError)

    # -- policy interface -------------------------------------------------------------------
    def infer(self, obs: dict) -> dict[str, Any]:
        """Send ``obs`` (our keys) and return ``{"actions": (H, 7), "server_timing": ..., ...}``."""
        from glovla.policies import msgpack_numpy

        if self._image_size is None and self._metadata is None:
            self.connect()  # the server may announce the image size it wants
        payload = msgpack_numpy.packb(to_openpi_obs(obs, self.image_size))

        def roundtrip(ws):
            ws.send(payload)
            return ws.recv(timeout=self.request_timeout_s)

        reply = self._with_retries(roundtrip)
        if isinstance(reply, str):
            raise RemotePolicyError(f"{self._who} raised an error:\n{reply}")
        try:
            result = msgpack_numpy.unpackb(reply)
        except Exception as exc:  # noqa: BLE001 - any decoder error: the bytes are not a reply
            raise RemotePolicyError(f"{self._who} answered {len(reply)} bytes that are not a msgpack map "
                                    f"({type(exc).__name__}: {exc}); is this an openpi policy server?") from None
        out: dict[str, Any] = {"actions": actions_from_reply(result, self._who, self.expect_horizon)}
        for key in ("server_timing", "policy_timing"):
            if key in result:
                out[key] = result[key]
        return out

    def reset(self) -> None:
        """Nothing to reset remotely (see the class docstring)."""

    def __enter__(self) -> OpenPIClientPolicy:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
