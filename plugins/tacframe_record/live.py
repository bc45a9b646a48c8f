"""``tacframe run --live [PORT]``: the episode as it runs, in Foxglove, over the SDK's WebSocket
server (the ``viz`` extra). The same messages as a recording's Foxglove channels
(foxglove_scene.py): transforms, marker clouds, S1 arrows and logs, at the control rate. Connect
Foxglove to ``ws://localhost:PORT``. The server stops when the episode ends.

A simulated episode (the host in lock-step) runs as fast as it can; with a live view it is paced
to ``speed`` times real time (``--live-speed``, 1 by default; 0 leaves it unpaced), so that what
the view shows can be watched: each control cycle waits for the wall clock. A real rig runs in
real time already and is never paced."""
from __future__ import annotations

import time

import tacframe
from tacframe.extras import require
from tacframe_record import foxglove_scene


class LiveView:
    def __init__(self, port: int, speed: float = 1.0):
        if speed < 0:
            raise ValueError("--live-speed must be >= 0 (0: unpaced)")
        self.speed = float(speed)
        self._paced = False
        self._t0: tuple[float, float] | None = None     # (simulated s, wall s) at the start
        foxglove = require("foxglove", "viz")
        from foxglove import channels
        self._server = foxglove.start_server(port=int(port))
        self._kinds = {"/tf": channels.FrameTransformsChannel,
                       "/markers": channels.PointCloudChannel,
                       "/s1": channels.SceneUpdateChannel, "/log": channels.LogChannel}
        self._channels: dict = {}
        self._scene: foxglove_scene.Scene | None = None
        # Channels made before a client connects reach it in the server's first advertisement;
        # one made while it is connected is advertised to it, and a subscription sent right
        # back can reach the SDK's server a moment before it takes subscriptions to that
        # channel ("Unknown channel ID"). So the transforms and the log exist from the start,
        # and the sensors' channels from the episode's start, before the first message.
        for topic in ("/tf", "/log"):
            self._channel(topic)

    @property
    def port(self) -> int:
        return self._server.port

    def _channel(self, topic: str):
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = self._kinds["/" + topic.strip("/").split("/")[0]](topic)
        return ch

    def _log(self, topic: str, message, t_s: float) -> None:
        self._channel(topic).log(message, log_time=int(round(t_s * 1e9)))

    @tacframe.hookimpl
    def tacframe_episode_start(self, info: dict) -> None:
        self._scene = foxglove_scene.Scene(foxglove_scene.roles_of(info))
        self._paced = bool(info.get("lockstep")) and self.speed > 0
        for role, _ in self._scene.roles:
            for kind in ("markers", "s1"):
                self._channel(f"/{kind}/{role}")

    @tacframe.hookimpl
    def tacframe_cycle(self, record) -> None:
        for topic, message in self._scene.cycle(record):
            self._log(topic, message, record.t_s)
        if self._paced:
            self._pace(record.t_s)

    def _pace(self, t_s: float) -> None:
        """Sleep until the wall clock has caught up with the simulated one, at ``speed``."""
        now = time.monotonic()
        if self._t0 is None:
            self._t0 = (t_s, now)
            return
        ahead = (t_s - self._t0[0]) / self.speed - (now - self._t0[1])
        if ahead > 0:
            time.sleep(ahead)

    @tacframe.hookimpl
    def tacframe_event(self, event: dict) -> None:
        if self._scene is not None:
            self._log("/log", self._scene.log(event), event["t_s"])

    @tacframe.hookimpl
    def tacframe_episode_end(self, result: dict) -> None:
        self._server.stop()
