"""Reading a recording back, tolerating a file cut short by a crash."""
from __future__ import annotations

import json
from collections import defaultdict

from mcap.exceptions import McapError
from mcap.stream_reader import StreamReader

from tacframe.errors import ConfigError


def read(path: str) -> tuple[dict[str, list[dict]], bool]:
    """topic -> messages (decoded JSON, in log order), and whether the file was complete."""
    out: dict[str, list[dict]] = defaultdict(list)
    channels: dict[int, str] = {}
    complete = False
    try:
        with open(path, "rb") as f:
            try:
                for record in StreamReader(f).records:
                    kind = type(record).__name__
                    if kind == "Channel":           # tacframe's own channels are JSON; the
                        if record.message_encoding == "json":    # Foxglove views are not read
                            channels[record.id] = record.topic
                    elif kind == "Message" and record.channel_id in channels:
                        out[channels[record.channel_id]].append(json.loads(record.data))
                    elif kind == "Footer":
                        complete = True
            except (McapError, EOFError, ValueError) as exc:  # cut short: keep what was whole
                if not out and "magic" in str(exc).lower():
                    raise ConfigError(f"not an MCAP file: {exc}", file=path) from None
    except FileNotFoundError:
        raise ConfigError("no such file", file=path) from None
    _rebuild_positions(out)
    return dict(out), complete


def _rebuild_positions(topics: dict) -> None:
    """Frames recorded as ``"positions_mm": "reference"`` get reference + displacements back, as
    the same packed array the recorder would have written (exact: checked when recording)."""
    from tacframe_record import codec
    for topic, msgs in topics.items():
        if not topic.startswith("/tactile/"):
            continue
        ref_msgs = topics.get("/tactile_reference/" + topic[len("/tactile/"):])
        ref = codec.unpack(ref_msgs[0]["reference_mm"]) if ref_msgs else None
        for m in msgs:
            if m.get("positions_mm") == "reference" and ref is not None:
                m["positions_mm"] = codec.pack(ref + codec.unpack(m["displacements_mm"]))
