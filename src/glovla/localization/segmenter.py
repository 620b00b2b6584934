"""``segmenter://HOST:PORT``: masks from an external segmentation server, back-projected with our depth.

A SAM-family model on a GPU machine can stand behind this. The wire protocol is small, one
WebSocket connection, every message msgpack with explicit NumPy arrays
(:mod:`glovla.policies.msgpack_numpy`; never pickle), 127.0.0.1 by default:

1. on connect the server sends its metadata, a map (e.g. ``{"model": "sam3", "version": 1}``);
   ``"protocol": "glovla-segmenter/1"`` must be in it;
2. per request the client sends ``{"image": (H, W, 3) uint8 RGB, rows top-down,
   "queries": [str, ...]}`` (the target's name, e.g. ``"alphabet soup"``, and ``"basket"``);
3. the server replies ``{"masks": (Q, H, W) bool, "scores": (Q,) float in [0, 1]}``, one mask per
   query (an all-false mask and score 0 when it found nothing), or ``{"error": str}``.

Anything else is a :class:`SegmenterError` that names what was wrong. The depth map and the
camera calibration come from the simulator (:meth:`glovla.sim.LiberoSim.render_depth_segmentation`);
only the masks come from the server.
"""

from __future__ import annotations

from urllib.parse import urlparse

import numpy as np

from glovla.errors import UserError
from glovla.extras import require
from glovla.localization.base import LocalizerSpecError
from glovla.localization.depth import DepthLocalizer

PROTOCOL = "glovla-segmenter/1"


class SegmenterError(UserError, RuntimeError):
    """The segmentation server is unreachable or its reply breaks the protocol."""


def check_reply(reply, queries: list[str], shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """``(masks (Q, H, W) bool, scores (Q,))`` of a reply, or :class:`SegmenterError` saying what is wrong."""
    if not isinstance(reply, dict):
        raise SegmenterError(f"segmenter reply is {type(reply).__name__}, expected a map with 'masks' and 'scores'")
    if "error" in reply:
        raise SegmenterError(f"segmenter says: {reply['error']}")
    missing = [k for k in ("masks", "scores") if k not in reply]
    if missing:
        raise SegmenterError(f"segmenter reply lacks {missing} (has {sorted(reply)})")
    masks, scores = np.asarray(reply["masks"]), np.asarray(reply["scores"], dtype=np.float64)
    want = (len(queries), *shape)
    if masks.shape != want:
        raise SegmenterError(f"segmenter masks have shape {masks.shape}, expected {want} (one per query)")
    if masks.dtype != bool:
        raise SegmenterError(f"segmenter masks have dtype {masks.dtype}, expected bool")
    if scores.shape != (len(queries),) or not np.all(np.isfinite(scores)):
        raise SegmenterError(f"segmenter scores must be {len(queries)} finite numbers, got {scores.tolist()}")
    return masks, scores


class SegmenterClient:
    """The client side of the protocol (see the module docstring)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8010, timeout_s: float = 10.0):
        self.uri = f"ws://{host}:{port}"
        self.timeout_s = timeout_s
        self._ws = None
        self.metadata: dict = {}

    def _connect(self):
        from glovla.policies import msgpack_numpy

        client = require("websockets.sync.client")
        try:
            ws = client.connect(self.uri, open_timeout=self.timeout_s, close_timeout=1.0, compression=None,
                                max_size=None)
        except OSError as e:
            raise SegmenterError(f"cannot reach the segmenter at {self.uri}: {e}") from None
        ws.__enter__()
        meta = msgpack_numpy.unpackb(ws.recv(timeout=self.timeout_s))
        if not isinstance(meta, dict) or meta.get("protocol") != PROTOCOL:
            ws.close()
            raise SegmenterError(f"{self.uri} is not a {PROTOCOL} server (metadata {meta!r})")
        self._ws, self.metadata = ws, meta
        return ws

    def segment(self, image: np.ndarray, queries: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Masks (Q, H, W) bool and scores (Q,) for ``queries`` in ``image`` (H, W, 3) uint8."""
        from glovla.policies import msgpack_numpy

        ws = self._ws or self._connect()
        ws.send(msgpack_numpy.packb({"image": np.ascontiguousarray(image, dtype=np.uint8), "queries": list(queries)}))
        try:
            raw = ws.recv(timeout=self.timeout_s)
        except TimeoutError:
            raise SegmenterError(f"the segmenter at {self.uri} did not answer within {self.timeout_s} s") from None
        try:
            reply = msgpack_numpy.unpackb(raw)
        except Exception as e:  # noqa: BLE001 - any decoding error is a protocol error
            raise SegmenterError(f"segmenter reply is not msgpack: {e}") from None
        return check_reply(reply, queries, image.shape[:2])

    def close(self) -> None:
        ws, self._ws = self._ws, None
        if ws is not None:
            ws.close()


class SegmenterLocalizer(DepthLocalizer):
    """Masks from a segmentation server (by the target's and the basket's names), our depth back-projection."""

    min_score = 0.3

    def __init__(self, host: str, port: int):
        super().__init__()
        self.spec = f"segmenter://{host}:{port}"
        self.client = SegmenterClient(host, port)

    @classmethod
    def from_url(cls, url: str) -> SegmenterLocalizer:
        u = urlparse(url)
        if u.scheme != "segmenter" or not u.hostname or not u.port:
            raise LocalizerSpecError(f"localizer {url!r}: expected segmenter://HOST:PORT")
        return cls(u.hostname, u.port)

    def masks(self, frame: dict, sim) -> tuple[np.ndarray, np.ndarray]:
        queries = [sim.task.object_label, "basket"]
        masks, scores = self.client.segment(frame["rgb"], queries)
        return tuple(m if s >= self.min_score else np.zeros_like(m) for m, s in zip(masks, scores))
