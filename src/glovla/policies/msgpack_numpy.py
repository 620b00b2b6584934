"""msgpack with explicit NumPy encoding: the wire format of openpi's policy servers, never pickle.

An array travels as a map with bytes keys::

    {b"__ndarray__": True, b"data": <raw C-order bytes>, b"dtype": "<f4", b"shape": [H, W, 3]}

and a NumPy scalar as ``{b"__npgeneric__": True, b"data": <python value>, b"dtype": "<f8"}``.
This is the layout openpi-client's ``msgpack_numpy`` writes and reads, so either side can talk to
the other. Object, void (structured) and complex dtypes are rejected on both encode and decode:
nothing here ever executes or unpickles what arrives.

Usage::

    from glovla.policies import msgpack_numpy
    data = msgpack_numpy.packb({"actions": np.zeros((10, 7), np.float32)})
    msgpack_numpy.unpackb(data)["actions"].shape   # (10, 7)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from glovla.extras import require

msgpack = require("msgpack")

#: dtype kinds that never cross the wire: object (would need pickle), void/structured, complex.
REJECTED_KINDS = frozenset("OVc")


def _check_dtype(dtype: np.dtype) -> np.dtype:
    if dtype.kind in REJECTED_KINDS or dtype.hasobject:
        raise ValueError(f"dtype {dtype} cannot be sent: object, structured and complex dtypes are "
                         f"not supported (kinds {sorted(REJECTED_KINDS)})")
    return dtype


def pack_array(obj: Any) -> Any:
    """msgpack ``default`` hook: encode ``np.ndarray`` / ``np.generic``; anything else unchanged."""
    if isinstance(obj, np.ndarray):
        _check_dtype(obj.dtype)
        return {b"__ndarray__": True, b"data": obj.tobytes(order="C"), b"dtype": obj.dtype.str,
                b"shape": list(obj.shape)}
    if isinstance(obj, np.generic):
        _check_dtype(obj.dtype)
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    return obj


def unpack_array(obj: dict) -> Any:
    """msgpack ``object_hook``: decode the maps written by :func:`pack_array`.

    Arrays come back as writable, C-contiguous copies (not views of the message buffer).
    """
    if b"__ndarray__" in obj:
        dtype = _check_dtype(np.dtype(obj[b"dtype"]))
        shape = tuple(int(n) for n in obj[b"shape"])
        data = obj[b"data"]
        expected = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        if len(data) != expected:
            raise ValueError(f"array of shape {shape} and dtype {dtype} needs {expected} bytes, got {len(data)}")
        return np.frombuffer(data, dtype=dtype).reshape(shape).copy()
    if b"__npgeneric__" in obj:
        dtype = _check_dtype(np.dtype(obj[b"dtype"]))
        return dtype.type(obj[b"data"])
    return obj


def packb(obj: Any) -> bytes:
    """Serialize ``obj`` (nested dicts/lists of numbers, str, bytes, arrays) to msgpack bytes."""
    return msgpack.packb(obj, default=pack_array, use_bin_type=True)


def unpackb(data: bytes) -> Any:
    """Inverse of :func:`packb`; also reads what openpi-client's ``msgpack_numpy.packb`` writes."""
    return msgpack.unpackb(data, object_hook=unpack_array, raw=False)


def Packer() -> "msgpack.Packer":  # noqa: N802 - mirrors msgpack.Packer
    """A reusable packer with the array hook (faster than :func:`packb` in a loop)."""
    return msgpack.Packer(default=pack_array, use_bin_type=True)
