"""``tacframe run --live [PORT]``: the episode as it runs, in Foxglove, over the SDK's WebSocket
server (the ``viz`` extra). The same messages as a recording's Foxglove channels
(foxglove_scene.py): transforms, marker clouds, S1 arrows and logs, at the control rate. Connect
Foxglove to ``ws://localhost:PORT``. The server stops when the episode ends."""
from __future__ import annotations

import numpy as np

import tacframe
from tacframe.extras import require
from tacframe_record import foxglove_scene


class LiveView:
    def __init__(self, port: int):
        foxglove = require("foxglove", "viz")
        from foxglove import channels
        self._server = foxglove.start_server(port=int(port))
        self._kinds = {"/tf": channels.FrameTransformsChannel,
                       "/markers": channels.PointCloudChannel,
                       "/s1": channels.SceneUpdateChannel, "/log": channels.LogChannel}
        self._channels: dict = {}
        self._scene: foxglove_scene.Scene | None = None

    @property
    def port(self) -> int:
        return self._server.port

    def _log(self, topic: str, message, t_s: float) -> None:
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = self._kinds["/" + topic.strip("/").split("/")[0]](topic)
        ch.log(message, log_time=int(round(t_s * 1e9)))

    @tacframe.hookimpl
    def tacframe_episode_start(self, info: dict) -> None:
        self._scene = foxglove_scene.Scene(foxglove_scene.roles_of(info))

    @tacframe.hookimpl
    def tacframe_cycle(self, record) -> None:
        for topic, message in self._scene.cycle(record):
            self._log(topic, message, record.t_s)

    @tacframe.hookimpl
    def tacframe_event(self, event: dict) -> None:
        if self._scene is not None:
            self._log("/log", self._scene.log(event), event["t_s"])

    @tacframe.hookimpl
    def tacframe_episode_end(self, result: dict) -> None:
        self._server.stop()
