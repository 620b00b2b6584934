"""A fake segmentation server speaking glovla's protocol (``fake_server`` fixture)."""

import threading
from contextlib import contextmanager

import pytest

from glovla.localization.segmenter import PROTOCOL
from glovla.policies import msgpack_numpy


@contextmanager
def _serve(reply_of, metadata=None):
    """A websocket server speaking the protocol; ``reply_of(request) -> reply`` (bytes sent raw)."""
    from websockets.sync.server import serve

    def handler(ws):
        ws.send(msgpack_numpy.packb(metadata if metadata is not None else {"protocol": PROTOCOL, "model": "fake"}))
        for msg in ws:
            out = reply_of(msgpack_numpy.unpackb(msg))
            ws.send(out if isinstance(out, bytes) else msgpack_numpy.packb(out))

    with serve(handler, "127.0.0.1", 0) as server:
        threading.Thread(target=server.serve_forever, daemon=True).start()
        yield server.socket.getsockname()[1]
        server.shutdown()

@pytest.fixture
def fake_server():
    """``fake_server(reply_of, metadata=None)``: a context manager yielding the port of a local server."""
    return _serve
