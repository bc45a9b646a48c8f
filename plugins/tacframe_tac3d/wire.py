"""The Tac3D UDP wire format (shared/specs/TAC3D-UDP.md), as pure functions.

A frame is pkt_num + 1 datagrams, each starting with ``<I H H`` = (serial, pkt_num, pkt_index):
index 0 carries the YAML head, 1..pkt_num the data blob in order. Every check here raises
:class:`Malformed` with a short reason; the receiver counts reasons and drops the datagram.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np
import yaml

HEADER = struct.Struct("<IHH")
CHUNK_BYTES = 1392              # what vendor senders use; receivers must not rely on it
MAX_PKT_NUM = 4096              # 5.7 MB frames at most: bounds memory per pending frame
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class Malformed(ValueError):
    """A datagram or frame that is not in the format; ``reason`` is the counter's key."""

    def __init__(self, reason: str, detail: str = ""):
        self.reason = reason
        super().__init__(f"{reason}: {detail}" if detail else reason)


@dataclass(frozen=True)
class Item:
    name: str
    type: str
    offset: int
    length: int
    height: int = 0
    width: int = 0


@dataclass
class Frame:
    """A decoded frame: the head's fields and the data items as numpy arrays (views on the blob)."""

    sn: str
    index: int
    timestamp: float
    msg: str | None
    fields: dict
    source: tuple = ()
    serial: int = 0


def parse_datagram(data: bytes) -> tuple[int, int, int, memoryview]:
    if len(data) < HEADER.size:
        raise Malformed("short", f"{len(data)} bytes")
    serial, pkt_num, pkt_index = HEADER.unpack_from(data)
    if pkt_num == 0 or pkt_num > MAX_PKT_NUM:
        raise Malformed("bad_pkt_num", str(pkt_num))
    if pkt_index > pkt_num:
        raise Malformed("index_beyond_num", f"{pkt_index} > {pkt_num}")
    return serial, pkt_num, pkt_index, memoryview(data)[HEADER.size:]


def _item(raw, blob_len: int) -> Item:
    if not isinstance(raw, dict):
        raise Malformed("head_types", "a data item is not a mapping")
    try:
        name, typ = raw["name"], raw["type"]
        offset, length = raw["offset"], raw["length"]
    except KeyError as exc:
        raise Malformed("head_types", f"a data item lacks {exc}") from None
    if not isinstance(name, str) or not isinstance(typ, str):
        raise Malformed("head_types", "name and type must be strings")
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in (offset, length)):
        raise Malformed("head_types", f"{name}: offset and length must be integers")
    if offset < 0 or length < 0 or offset + length > blob_len:
        raise Malformed("out_of_blob", f"{name}: [{offset}, {offset + length}) of {blob_len}")
    h = w = 0
    if typ == "mat":
        h, w, dt = raw.get("height"), raw.get("width"), raw.get("dtype")
        if dt != "f64":
            raise Malformed("bad_dtype", f"{name}: {dt!r}")
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in (h, w)):
            raise Malformed("head_types", f"{name}: height and width must be integers")
        if h * w * 8 != length:
            raise Malformed("bad_mat_length", f"{name}: {h} x {w} x 8 != {length}")
    elif typ == "f64" and length != 8 or typ == "i32" and length != 4:
        raise Malformed("bad_scalar_length", f"{name}: {typ} of {length} bytes")
    return Item(name, typ, offset, length, h, w)


class HeadDecoder:
    """YAML heads, decoded safely. The data layout repeats from frame to frame, so it is parsed
    once per distinct layout text and reused (bounded cache)."""

    def __init__(self, max_layouts: int = 64):
        self._layouts: dict[bytes, list] = {}
        self.max_layouts = max_layouts

    def decode(self, head: bytes) -> tuple[dict, list]:
        head = head.split(b"\0", 1)[0]
        try:
            head.decode("ascii")
        except UnicodeDecodeError:
            raise Malformed("head_not_ascii") from None
        cut = head.find(b"\ndata:")
        if cut < 0 and head.startswith(b"data:"):
            cut = 0
        top_text, layout_text = (head[:cut], head[cut:]) if cut >= 0 else (head, b"")
        try:
            top = yaml.load(top_text, Loader=_Loader) if top_text.strip() else {}
            layout = self._layouts.get(layout_text)
            if layout is None:
                parsed = yaml.load(layout_text, Loader=_Loader) if layout_text else {}
                layout = (parsed or {}).get("data") if isinstance(parsed, dict) else None
                if len(self._layouts) >= self.max_layouts:
                    self._layouts.clear()
                self._layouts[layout_text] = layout
        except yaml.YAMLError as exc:
            raise Malformed("head_not_yaml", str(exc).splitlines()[0]) from None
        if not isinstance(top, dict):
            raise Malformed("head_types", "the head is not a mapping")
        if layout is None and "data" in top:
            layout = top["data"]
        if not isinstance(layout, list):
            raise Malformed("head_types", "data must be a list of items")
        return top, layout


def decode_frame(top: dict, layout: list, blob: bytes) -> Frame:
    sn, index, ts = top.get("SN"), top.get("index"), top.get("timestamp")
    if not isinstance(sn, str):
        raise Malformed("head_types", "SN must be a string")
    if not isinstance(index, int) or isinstance(index, bool):
        raise Malformed("head_types", "index must be an integer")
    if not isinstance(ts, (int, float)) or isinstance(ts, bool) or not math.isfinite(ts):
        raise Malformed("head_types", "timestamp must be a finite number")
    msg = top.get("msg")
    fields: dict = {}
    items = [_item(raw, len(blob)) for raw in layout]
    end = max((it.offset + it.length for it in items), default=0)
    if end != len(blob):              # a chunk longer (or a frame longer) than the head declares
        raise Malformed("blob_length", f"the items end at {end}, the blob has {len(blob)}")
    for it in items:
        if it.type == "mat":
            fields[it.name] = np.frombuffer(blob, "<f8", it.height * it.width, it.offset
                                            ).reshape(it.height, it.width)
        elif it.type == "f64":
            fields[it.name] = float(np.frombuffer(blob, "<f8", 1, it.offset)[0])
        elif it.type == "i32":
            fields[it.name] = int(np.frombuffer(blob, "<i4", 1, it.offset)[0])
        else:                         # img and unknown types: the raw bytes
            fields[it.name] = bytes(blob[it.offset:it.offset + it.length])
    return Frame(sn, index, float(ts), msg if isinstance(msg, str) else None, fields)


def encode_frame(sn: str, index: int, timestamp: float, fields: dict, serial: int,
                 msg: str | None = None, chunk_bytes: int = CHUNK_BYTES) -> list[bytes]:
    """Datagrams for one frame. ``fields``: name -> 2-D float array (mat), float (f64) or
    int (i32)."""
    items, parts, offset = [], [], 0
    for name, value in fields.items():
        if isinstance(value, np.ndarray):
            a = np.ascontiguousarray(value, dtype="<f8")
            h, w = a.shape if a.ndim == 2 else (1, a.size)
            data = a.tobytes()
            items.append(f"  - {{name: {name}, type: mat, dtype: f64, height: {h}, width: {w}, "
                         f"offset: {offset}, length: {len(data)}}}")
        elif isinstance(value, float):
            data = struct.pack("<d", value)
            items.append(f"  - {{name: {name}, type: f64, offset: {offset}, length: 8}}")
        else:
            data = struct.pack("<i", int(value))
            items.append(f"  - {{name: {name}, type: i32, offset: {offset}, length: 4}}")
        parts.append(data)
        offset += len(data)
    blob = b"".join(parts)
    head = [f"SN: {sn}", f"index: {index}", f"timestamp: {timestamp!r}"]
    if msg is not None:
        head.append(f"msg: {msg!r}")
    head.append("data:")
    text = ("\n".join(head + items) + "\n").encode("ascii") + b"\0"
    chunks = [blob[i:i + chunk_bytes] for i in range(0, len(blob), chunk_bytes)] or [b""]
    pkt_num = len(chunks)
    out = [HEADER.pack(serial & 0xFFFFFFFF, pkt_num, 0) + text]
    out += [HEADER.pack(serial & 0xFFFFFFFF, pkt_num, k + 1) + c for k, c in enumerate(chunks)]
    return out
