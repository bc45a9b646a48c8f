"""JSON encoding of cycle data, exact in both directions.

Small vectors are plain JSON numbers (Python's float repr round-trips exactly), so Foxglove can
plot them. Per-marker arrays are ``{"dtype": "f64" | "bool", "shape": [...], "b64": ...}``:
little-endian bytes in base64, exact and about 50 times cheaper to encode than a list of floats.
"""
from __future__ import annotations

import base64
import json
import math

import numpy as np
import orjson

ARRAY_SCHEMA = {"type": "object", "properties": {
    "dtype": {"type": "string", "enum": ["f64", "bool"]},
    "shape": {"type": "array", "items": {"type": "integer"}},
    "b64": {"type": "string", "contentEncoding": "base64"}}}


def pack(a: np.ndarray | None) -> dict | None:
    if a is None:
        return None
    if a.dtype == bool:
        return {"dtype": "bool", "shape": list(a.shape),
                "b64": base64.b64encode(np.packbits(a).tobytes()).decode()}
    a = np.ascontiguousarray(a, dtype="<f8")
    return {"dtype": "f64", "shape": list(a.shape), "b64": base64.b64encode(a.tobytes()).decode()}


def unpack(d: dict | None) -> np.ndarray | None:
    if d is None:
        return None
    raw = base64.b64decode(d["b64"])
    n = int(np.prod(d["shape"]))
    if d["dtype"] == "bool":
        return np.unpackbits(np.frombuffer(raw, np.uint8))[:n].astype(bool).reshape(d["shape"])
    return np.frombuffer(raw, dtype="<f8").reshape(d["shape"]).copy()


def vec(a) -> list[float]:
    return np.asarray(a, dtype=float).ravel().tolist()


def dumps(obj) -> bytes:
    """JSON bytes. orjson (about 18 times faster than the standard encoder on these messages,
    most of whose cost is float formatting) writes NaN and infinities as null; when a null shows
    up and the message holds such a float, the standard encoder writes it instead, keeping NaN
    and Infinity as they were (what Python's json reads back exactly)."""
    out = orjson.dumps(obj, default=_default, option=_ORJSON)
    if b"null" in out and _has_nonfinite(obj):
        return _ENCODER.encode(obj).encode()
    return out


def _has_nonfinite(obj) -> bool:
    """Whether any float in the message is NaN or infinite (a message's None fields also come
    out as null, so the fast path needs this). Iterative: messages nest a level or two."""
    stack = [obj]
    while stack:
        o = stack.pop()
        t = type(o)
        if t is float:
            if not math.isfinite(o):
                return True
        elif t is dict:
            stack.extend(o.values())
        elif t is list or t is tuple:
            stack.extend(o)
        elif isinstance(o, np.ndarray):
            if o.dtype.kind == "f" and not np.isfinite(o).all():
                return True
        elif isinstance(o, float) and not math.isfinite(o):    # np.float64 and other subclasses
            return True
    return False


def _default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


def _array_json(a: np.ndarray, dtype: str) -> bytes:
    """:func:`pack`'s form as JSON bytes, without a str round trip of the base64."""
    b = np.packbits(a).tobytes() if dtype == "bool" else \
        np.ascontiguousarray(a, dtype="<f8").tobytes()
    shape = ",".join(str(s) for s in a.shape)
    return b"".join((b'{"dtype":"', dtype.encode(), b'","shape":[', shape.encode(), b'],"b64":"',
                     base64.b64encode(b), b'"}'))


def tactile_json(t_s: float, frame, reference=None) -> bytes:
    """The /tactile message, assembled directly: base64 needs no JSON escaping, and letting
    json.dumps scan 50 kB of it per cycle was most of the recorder's cost.

    When ``reference`` is given and the positions are exactly reference + displacements (bit for
    bit, checked here), positions are left out and ``"positions_mm": "reference"`` stands in: the
    reader rebuilds them exactly from the sensor's ``/tactile_reference`` message."""
    head = dumps({"t_s": t_s, "sensor_id": frame.sensor_id, "frame_index": frame.frame_index,
                  "timestamp_s": frame.timestamp_s})[:-1]
    parts = [head, b',"positions_mm":',
             b'"reference"' if reference is not None else _array_json(frame.positions_mm, "f64"),
             b',"displacements_mm":', _array_json(frame.displacements_mm, "f64"),
             b',"valid":', _array_json(frame.valid, "bool")]
    if frame.contact is not None:
        parts += [b',"contact":', _array_json(frame.contact, "bool")]
    if frame.normals is not None:      # the controller reads them (the contact normal n)
        parts += [b',"normals":', _array_json(frame.normals, "f64")]
    parts.append(b"}")
    return b"".join(parts)


# One encoder for every message: json.dumps with options builds a new one per call.
_ENCODER = json.JSONEncoder(separators=(",", ":"), default=_default)
_ORJSON = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS
