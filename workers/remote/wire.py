"""msgpack with NumPy arrays, in the layout openpi's ``msgpack_numpy`` uses on the wire:

    ndarray -> {"__ndarray__": True, "data": raw bytes, "dtype": dtype.str, "shape": [...]}
    numpy scalar -> {"__npgeneric__": True, "data": item, "dtype": dtype.str}

Nothing is ever unpickled. Decoding rejects object, void (structured) and complex dtypes, and any
array whose byte count does not match its shape; message size is capped by the transport.
(msgpack, not pickle or JSON: safe, schema-free and ~4x faster than pickle for arrays.)
"""

from __future__ import annotations

import math

import msgpack
import numpy as np

REJECTED_KINDS = ("O", "V", "c")


class WireError(ValueError):
    """A message that does not decode to plain data and arrays of plain dtypes."""


def _encode(obj):
    if isinstance(obj, (np.ndarray, np.generic)) and obj.dtype.kind in REJECTED_KINDS:
        raise WireError(f"cannot send arrays of dtype {obj.dtype} (object, structured and complex are refused)")
    if isinstance(obj, np.ndarray):
        return {b"__ndarray__": True, b"data": np.ascontiguousarray(obj).tobytes(), b"dtype": obj.dtype.str,
                b"shape": list(obj.shape)}
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"cannot send {type(obj).__name__}")


def _dtype(name) -> np.dtype:
    try:
        dtype = np.dtype(name.decode() if isinstance(name, bytes) else str(name))
    except TypeError as err:
        raise WireError(f"unknown dtype {name!r}") from err
    if dtype.kind in REJECTED_KINDS or dtype.hasobject:
        raise WireError(f"refusing an array of dtype {dtype} (object, structured and complex are never decoded)")
    return dtype


def _decode(obj: dict):
    if b"__ndarray__" in obj or "__ndarray__" in obj:
        get = (lambda k: obj.get(k.encode(), obj.get(k)))
        dtype, shape, data = _dtype(get("dtype")), get("shape"), get("data")
        if not isinstance(data, bytes) or not isinstance(shape, (list, tuple)) or \
                not all(isinstance(d, int) and d >= 0 for d in shape):
            raise WireError("malformed array: needs bytes data and a list of non-negative int dims")
        if len(data) != math.prod(shape) * dtype.itemsize:
            raise WireError(f"array data has {len(data)} bytes, shape {list(shape)} of {dtype} needs "
                            f"{math.prod(shape) * dtype.itemsize}")
        return np.frombuffer(data, dtype=dtype).reshape(shape)
    if b"__npgeneric__" in obj or "__npgeneric__" in obj:
        get = (lambda k: obj.get(k.encode(), obj.get(k)))
        return _dtype(get("dtype")).type(get("data"))
    return obj


def packb(obj) -> bytes:
    return msgpack.packb(obj, default=_encode, use_bin_type=True)


def unpackb(data: bytes):
    try:
        return msgpack.unpackb(data, object_hook=_decode, raw=False, strict_map_key=False)
    except WireError:
        raise
    except (msgpack.UnpackException, ValueError, TypeError) as err:
        raise WireError(f"undecodable message: {err}") from err
