"""FlakySensor: the wrapped driver's frames, later, with holes, and now and then not at all."""
from collections import deque
from dataclasses import replace

import numpy as np

from tacframe import ConfigError
from tacframe.params import validate_params
from tacframe.plugins import default_manager


class FlakySensor:
    def __init__(self, params, ctx):
        self.p = params
        inner = dict(params["inner"])
        name = inner.pop("driver", None)
        if not isinstance(name, str):
            raise ConfigError("needs the wrapped driver's name", key=f"{ctx.role}.inner.driver")
        spec = default_manager().registry.get("tactile", name)
        inner_params = validate_params(spec.params, inner, f"{ctx.role}.inner")
        self.inner = spec.factory(inner_params, ctx)
        self.rng = np.random.default_rng([ctx.seed, 4242])
        self.queue = deque(maxlen=1000)
        self.latest = None
        self.last_index = None

    def open(self):
        self.inner.open()

    def close(self):
        self.inner.close()
        self.queue.clear()

    def zero(self):
        self.inner.zero()

    def read(self):
        f = self.inner.read()
        if f is not None and f.frame_index != self.last_index:
            self.last_index = f.frame_index
            if not self._stalled(f.timestamp_s):
                self.queue.append(self._degrade(f))
        if not self.queue:
            return self.latest
        now = self.queue[-1].timestamp_s
        while self.queue and self.queue[0].timestamp_s <= now - self.p["latency_s"] + 1e-12:
            self.latest = self.queue.popleft()
        return self.latest

    def _stalled(self, t):
        every = self.p["stall_every_s"]
        return every > 0 and (t % every) < self.p["stall_s"]

    def _degrade(self, f):
        if self.p["dropout_fraction"] <= 0:
            return f
        keep = self.rng.random(f.marker_count) >= self.p["dropout_fraction"]
        return replace(f, valid=f.valid & keep)

    def counters(self):
        inner = getattr(self.inner, "counters", None)
        return {"queued": len(self.queue), **(inner() if callable(inner) else {})}
