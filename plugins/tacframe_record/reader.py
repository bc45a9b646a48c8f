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
                    if kind == "Channel":
                        channels[record.id] = record.topic
                    elif kind == "Message":
                        out[channels[record.channel_id]].append(json.loads(record.data))
                    elif kind == "Footer":
                        complete = True
            except (McapError, EOFError, ValueError) as exc:  # cut short: keep what was whole
                if not out and "magic" in str(exc).lower():
                    raise ConfigError(f"not an MCAP file: {exc}", file=path) from None
    except FileNotFoundError:
        raise ConfigError("no such file", file=path) from None
    return dict(out), complete
