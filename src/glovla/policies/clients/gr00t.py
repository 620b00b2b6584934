"""A client for NVIDIA Isaac-GR00T policy servers (ZeroMQ REQ/REP + msgpack), LIBERO embodiment.

What the protocol is, and where it was read (NVIDIA/Isaac-GR00T):

- Transport (``gr00t/policy/server_client.py``, N1.6+; ``gr00t/eval/service.py``, N1.5): a REP
  socket on ``tcp://host:5555``. Each request is a msgpack map ``{"endpoint": name, "data": ...}``
  (plus ``"api_token"`` when the server wants one); the reply is the handler's result, or
  ``{"error": message}``. Endpoints: ``ping`` (no data; ``{"status": "ok", ...}``), ``get_action``,
  ``reset``, ``get_modality_config``, ``kill``.
- Arrays: ``{"__ndarray_class__": True, "as_npy": <np.save bytes>}``, saved and loaded with
  ``allow_pickle=False``; modality configs arrive as ``{"__ModalityConfig_class__": True,
  "as_json": ...}`` (a map in N1.6, a JSON string in N1.5) and are decoded to plain dicts here.
- ``get_action``: N1.6 sends ``data = {"observation": obs, "options": None}`` and replies
  ``[action, info]``; N1.5 sends ``data = obs`` and replies ``action``.
- ``reset`` (N1.6 only): ``data = {"options": None}``.

LIBERO keys (embodiment tag ``LIBERO_PANDA``, modality config ``libero_sim`` in
``gr00t/configs/data/embodiment_configs.py``; env wrapper ``gr00t/eval/sim/LIBERO/libero_env.py``;
N1.5: ``examples/Libero/custom_data_config.py`` and ``examples/Libero/eval/run_libero_eval.py``)::

    video.image, video.wrist_image       (B, T, H, W, 3) uint8, rotated 180 deg like ours, T = 1
    state.x|y|z                          (B, T, 1) float32, eef position, m
    state.roll|pitch|yaw                 (B, T, 1) float32, eef axis-angle (quat2axisangle), rad
    state.gripper                        (B, T, 2) float32, finger joint positions, m
    annotation.human.action.task_description   [prompt] * B
    -> action.x|y|z|roll|pitch|yaw|gripper     (B, 16, 1) float32

N1.6 takes the flat keys above through its ``--use-sim-policy-wrapper`` server (B = 1 here);
N1.5 drops the batch axis: video (T, H, W, 3), state (T, D), actions (T, D).

Gripper: GR00T's LIBERO checkpoints emit ``action.gripper`` in [0, 1]. N1.6's env maps it to
LIBERO by ``2 g - 1``, then ``sign``, then a sign flip (the RLDS convention 0 = close, 1 = open),
i.e. ``a = sign(1 - 2 g)``: GR00T's g *is* the paper's g (1 = open), so the conversion is
:func:`glovla.gripper.paper_to_libero`. N1.5's LIBERO eval applied ``2 g - 1`` without the flip
(1 = close); :class:`Gr00tClientPolicy` then converts ``1 - g`` (``gripper_one_is_open=False``).

Needs ``glovla[gr00t]`` (pyzmq, msgpack).
"""

from __future__ import annotations

import io
import json
import logging
import time
from typing import Any

import numpy as np

from glovla import constants as K
from glovla.extras import require
from glovla.gripper import paper_to_libero
from glovla.policies.base import BasePolicy, check_actions, clip_to_action_range
from glovla.policies.clients import PolicyConnectionError, RemotePolicyError, backoff_delay, check_retry_args

logger = logging.getLogger(__name__)

PROTOCOLS = ("n1.6", "n1.5")
VIDEO_KEYS = {K.IMAGE: "video.image", K.WRIST_IMAGE: "video.wrist_image"}
#: state key -> slice of our (8,) state
STATE_KEYS = {"state.x": slice(0, 1), "state.y": slice(1, 2), "state.z": slice(2, 3),
              "state.roll": slice(3, 4), "state.pitch": slice(4, 5), "state.yaw": slice(5, 6),
              "state.gripper": slice(6, 8)}
LANGUAGE_KEY = "annotation.human.action.task_description"
#: in LIBERO's action order (OSC_POSE deltas, then gripper)
ACTION_KEYS = ("action.x", "action.y", "action.z", "action.roll", "action.pitch", "action.yaw",
               "action.gripper")


# -- wire codec (GR00T's MsgSerializer layout) ----------------------------------------------
def _encode(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise ValueError(f"dtype {obj.dtype} cannot be sent (object arrays would need pickle)")
        buf = io.BytesIO()
        np.save(buf, obj, allow_pickle=False)
        return {"__ndarray_class__": True, "as_npy": buf.getvalue()}
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _decode(obj: dict) -> Any:
    if "__ndarray_class__" in obj:
        return np.load(io.BytesIO(obj["as_npy"]), allow_pickle=False)
    if "__ModalityConfig_class__" in obj:
        cfg = obj["as_json"]
        return json.loads(cfg) if isinstance(cfg, str) else cfg
    return obj


def packb(obj: Any) -> bytes:
    """Serialize like GR00T's ``MsgSerializer.to_bytes`` (arrays as ``.npy`` bytes, no pickle)."""
    return require("msgpack").packb(obj, default=_encode, use_bin_type=True)


def unpackb(data: bytes) -> Any:
    """Inverse of :func:`packb`; modality configs become plain dicts."""
    return require("msgpack").unpackb(data, object_hook=_decode, raw=False)


# -- observation and action conversion ------------------------------------------------------
def to_gr00t_obs(obs: dict, batched: bool = True) -> dict[str, Any]:
    """Our observation -> GR00T LIBERO keys (see the module docstring); T = 1, B = 1 if batched."""
    missing = [k for k in (K.IMAGE, K.WRIST_IMAGE, K.STATE, K.PROMPT) if k not in obs]
    if missing:
        raise KeyError(f"GR00T client needs observation keys {missing}; got {sorted(obs)}")
    state = np.asarray(obs[K.STATE], dtype=np.float32 if batched else np.float64)
    if state.shape != (8,):
        raise ValueError(f"observation {K.STATE!r} must have shape (8,), got {state.shape}")
    lead = (1, 1) if batched else (1,)
    out: dict[str, Any] = {}
    for ours, theirs in VIDEO_KEYS.items():
        img = np.asarray(obs[ours])
        if img.ndim != 3 or img.shape[-1] != 3 or img.dtype != np.uint8:
            raise ValueError(f"observation {ours!r} must be (H, W, 3) uint8, got {img.shape} {img.dtype}")
        out[theirs] = np.ascontiguousarray(img).reshape(lead + img.shape)
    for key, part in STATE_KEYS.items():
        out[key] = state[part].reshape(lead + (-1,))
    out[LANGUAGE_KEY] = [str(obs[K.PROMPT])]
    return out


def actions_from_gr00t(action: Any, who: str, batched: bool = True, gripper_one_is_open: bool = True,
                       binarize_gripper: bool = True) -> np.ndarray:
    """GR00T ``action.*`` map -> (T, 7) LIBERO actions (gripper -1 open / +1 close)."""
    if not isinstance(action, dict):
        raise ValueError(f"{who} replied with {type(action).__name__}; expected a map of action.* arrays")
    missing = [k for k in ACTION_KEYS if k not in action]
    if missing:
        raise ValueError(f"{who} reply lacks {missing}; got keys {sorted(action)}. Is it serving the "
                         f"LIBERO_PANDA embodiment (and, for N1.6, --use-sim-policy-wrapper)?")
    parts = []
    for key in ACTION_KEYS:
        arr = np.asarray(action[key], dtype=np.float64)
        if batched:
            if arr.ndim != 3 or arr.shape[0] != 1:
                raise ValueError(f"{who} returned {key} of shape {arr.shape}; expected (1, T, 1)")
            arr = arr[0]
        arr = arr.reshape(arr.shape[0], -1) if arr.ndim else arr.reshape(1, 1)
        if arr.shape[1] != 1:
            raise ValueError(f"{who} returned {key} with {arr.shape[1]} dims per step; expected 1")
        parts.append(arr)
    horizons = {p.shape[0] for p in parts}
    if len(horizons) != 1:
        raise ValueError(f"{who} returned action keys of different horizons {sorted(horizons)}")
    a = np.concatenate(parts, axis=1)
    g = a[:, -1] if gripper_one_is_open else 1.0 - a[:, -1]
    a[:, -1] = paper_to_libero(g)
    if binarize_gripper:
        a[:, -1] = np.sign(a[:, -1])
    return clip_to_action_range(check_actions(a, who=who))


class Gr00tClientPolicy(BasePolicy):
    """Our policy interface over a GR00T policy server serving LIBERO.

    Args:
        host, port: the server's ZeroMQ REP endpoint, ``tcp://host:port``.
        timeout_ms: limit for one reply, ms. A REQ socket whose request timed out is closed and
            recreated before the retry ("lazy pirate"): REQ cannot send twice without a reply.
        retries: extra attempts after a timeout or socket error (0 = one attempt).
        backoff_s: sleep before retry k is ``backoff_s * 2**k`` (capped at 10 s).
        api_token: sent as ``api_token`` in every request when the server requires one.
        protocol: ``"n1.6"`` (N1.6 / N1.7 ``run_gr00t_server.py --use-sim-policy-wrapper``) or
            ``"n1.5"`` (``scripts/inference_service.py --server``).
        gripper_one_is_open: GR00T gripper g = 1 means open; default True for n1.6, False for n1.5.
        binarize_gripper: send ``sign(a)`` to LIBERO as GR00T's own LIBERO evaluation does.
        expect_horizon: if set, the chunk length T the server must return.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 5555, timeout_ms: int = 15000, retries: int = 2,
                 backoff_s: float = 0.5, api_token: str | None = None, protocol: str = "n1.6",
                 gripper_one_is_open: bool | None = None, binarize_gripper: bool = True,
                 expect_horizon: int | None = None):
        check_retry_args(retries, backoff_s)
        if protocol not in PROTOCOLS:
            raise ValueError(f"unknown GR00T protocol {protocol!r}; valid: {list(PROTOCOLS)}")
        if int(timeout_ms) != timeout_ms or timeout_ms < 1:
            raise ValueError(f"timeout_ms must be an integer >= 1 (ms), got {timeout_ms!r}")
        if int(port) != port or not 0 < port <= 65535:
            raise ValueError(f"port must be an integer in [1, 65535], got {port!r}")
        self.zmq = require("zmq")
        self.endpoint = f"tcp://{host}:{int(port)}"
        self.timeout_ms = int(timeout_ms)
        self.retries = int(retries)
        self.backoff_s = float(backoff_s)
        self.api_token = api_token
        self.protocol = protocol
        self.gripper_one_is_open = (protocol == "n1.6") if gripper_one_is_open is None else bool(gripper_one_is_open)
        self.binarize_gripper = bool(binarize_gripper)
        self.expect_horizon = expect_horizon
        self._who = f"GR00T server at {self.endpoint}"
        self._context = self.zmq.Context()
        self._socket = None

    # -- transport --------------------------------------------------------------------------
    def _get_socket(self):
        if self._socket is None:
            sock = self._context.socket(self.zmq.REQ)
            sock.setsockopt(self.zmq.LINGER, 0)
            sock.setsockopt(self.zmq.SNDTIMEO, self.timeout_ms)
            sock.connect(self.endpoint)
            self._socket = sock
        return self._socket

    def _drop_socket(self) -> None:
        sock, self._socket = self._socket, None
        if sock is not None:
            sock.close(linger=0)

    def call(self, endpoint: str, data: Any = None, requires_input: bool = True) -> Any:
        """One request/reply with timeout, socket recreation and retries; raises on ``{"error"}``."""
        request: dict[str, Any] = {"endpoint": endpoint}
        if requires_input:
            request["data"] = data
        if self.api_token:
            request["api_token"] = self.api_token
        payload = packb(request)
        last = "no reply"
        for attempt in range(self.retries + 1):
            sock = self._get_socket()
            try:
                sock.send(payload)
                if sock.poll(self.timeout_ms, self.zmq.POLLIN):
                    reply = sock.recv()
                    break
                last = f"no reply within {self.timeout_ms} ms"
            except self.zmq.ZMQError as exc:
                last = repr(exc)
            self._drop_socket()
            logger.warning("%s: %s attempt %d/%d failed: %s", self._who, endpoint, attempt + 1,
                           self.retries + 1, last)
            if attempt < self.retries:
                time.sleep(backoff_delay(attempt, self.backoff_s))
        else:
            raise PolicyConnectionError(f"{self._who}: {endpoint!r} failed after {self.retries + 1} "
                                        f"attempt(s): {last}")
        if reply == b"ERROR":
            raise RemotePolicyError(f"{self._who} answered ERROR to {endpoint!r}; is it a GR00T policy server?")
        response = unpackb(reply)
        if isinstance(response, dict) and "error" in response:
            raise RemotePolicyError(f"{self._who} error on {endpoint!r}: {response['error']}")
        return response

    def ping(self) -> bool:
        """True when the server answers ``ping`` (within the timeout and retries)."""
        try:
            self.call("ping", requires_input=False)
            return True
        except (PolicyConnectionError, RemotePolicyError):
            return False

    def get_modality_config(self) -> dict:
        """The server's modality configs as plain dicts (``video``, ``state``, ``action``, ...)."""
        return self.call("get_modality_config", requires_input=False)

    # -- policy interface -------------------------------------------------------------------
    def infer(self, obs: dict) -> dict[str, Any]:
        """Query ``get_action``; returns ``{"actions": (T, 7)}`` in LIBERO's convention."""
        batched = self.protocol == "n1.6"
        gobs = to_gr00t_obs(obs, batched=batched)
        t0 = time.perf_counter()
        if batched:
            response = self.call("get_action", {"observation": gobs, "options": None})
            if not isinstance(response, (list, tuple)) or len(response) != 2:
                raise ValueError(f"{self._who} replied {type(response).__name__} to get_action; expected "
                                 f"[action, info] (N1.6). For an N1.5 server pass protocol='n1.5'")
            action = response[0]
        else:
            action = self.call("get_action", gobs)
        actions = actions_from_gr00t(action, self._who, batched=batched,
                                     gripper_one_is_open=self.gripper_one_is_open,
                                     binarize_gripper=self.binarize_gripper)
        if self.expect_horizon is not None and actions.shape[0] != self.expect_horizon:
            raise ValueError(f"{self._who} returned a chunk of {actions.shape[0]} actions; "
                             f"expected horizon {self.expect_horizon}")
        return {"actions": actions, "client_timing": {"roundtrip_ms": (time.perf_counter() - t0) * 1e3}}

    def reset(self) -> None:
        """Call the server's ``reset`` (N1.6); N1.5 servers have none, so nothing is sent."""
        if self.protocol == "n1.6":
            self.call("reset", {"options": None})

    def close(self) -> None:
        """Close the socket and the ZeroMQ context."""
        self._drop_socket()
        if not self._context.closed:
            self._context.term()

    def __enter__(self) -> Gr00tClientPolicy:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass
