"""The MCAP recorder: an observer registered for one run by ``tacframe run --record PATH``.

Each hook takes its snapshot at once (small messages are encoded to JSON bytes, tactile arrays
are copied) and queues it; every ``FLUSH_CYCLES`` cycles the queue is encoded, written and the
file flushed. Doing the MCAP writing and the base64 of the marker arrays for 15 cycles in one go
costs about a quarter less than cycle by cycle (the same work, with the interpreter's and the
CPU's caches warm: benchmarks/bench_record.py).

Crash safety: messages go into uncompressed chunks of ``CHUNK_BYTES``, so a process killed with
SIGKILL leaves every chunk finished by the last flush on disk, readable with the ``mcap`` stream
reader. A kill loses at most the last ``FLUSH_CYCLES`` cycles (0.5 s at 30 Hz) and the summary.

With the ``viz`` extra (foxglove-sdk) the recording also carries Foxglove's well-known messages,
transforms, marker clouds, S1 arrows and logs (foxglove_scene.py), so that it opens in
Foxglove's 3D panel; without it, the same recording without them.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import tacframe
from mcap.writer import CompressionType, IndexType, Writer
from tacframe_record import codec, foxglove_scene

CHUNK_BYTES = 256 * 1024
FLUSH_CYCLES = 15

_OBJ = {"type": "object"}
SCHEMAS = {
    "/meta": _OBJ,
    "/tactile": {"type": "object", "properties": {
        "t_s": {"type": "number"}, "sensor_id": {"type": "string"},
        "frame_index": {"type": "integer"}, "timestamp_s": {"type": "number"},
        "positions_mm": codec.ARRAY_SCHEMA, "displacements_mm": codec.ARRAY_SCHEMA,
        "valid": codec.ARRAY_SCHEMA, "contact": codec.ARRAY_SCHEMA,
        "normals": codec.ARRAY_SCHEMA}},
    "/features": {"type": "object", "properties": {
        "t_s": {"type": "number"}, "s1_mm": {"type": "array"}, "slip_mm": {"type": "number"},
        "s2_mm": {"type": "number"}, "loss": {"type": "number"}, "contact_count": {"type": "integer"}}},
    "/actions": _OBJ, "/command": _OBJ, "/state/gripper": _OBJ, "/state/arm": _OBJ,
    "/pose": _OBJ, "/events": _OBJ, "/outcome": _OBJ, "/tactile_reference": _OBJ,
}


class McapRecorder:
    def __init__(self, path: str):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "wb")
        # No compression: marker floats barely compress and LZ4 cost more than it saved. Chunk
        # indexes let readers seek; per-message indexes are left out (a reader scans a chunk).
        self._w = Writer(self._f, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE,
                         index_types=IndexType.CHUNK | IndexType.METADATA | IndexType.ATTACHMENT)
        self._w.start(profile="tacframe", library=f"tacframe-record {tacframe.__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._cycles = 0
        self.encode_s = 0.0     # every hook's own time, and the file's opening and closing
        self._closed = False
        self._refs: dict = {}
        self._queue: list[tuple[int, int, bytes | _FrameCopy]] = []   # channel, ns, data
        self._scene: foxglove_scene.Scene | None = None

    def _channel(self, topic: str) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            family = "/tactile" if topic.startswith("/tactile/") else \
                "/tactile_reference" if topic.startswith("/tactile_reference/") else topic
            sid = self._schemas.get(family)
            if sid is None:
                sid = self._w.register_schema(family.strip("/").replace("/", "."), "jsonschema",
                                              codec.dumps(SCHEMAS[family]))
                self._schemas[family] = sid
            cid = self._w.register_channel(topic, "json", sid)
            self._channels[topic] = cid
        return cid

    def _foxglove_channel(self, topic: str) -> int:
        """A protobuf channel of one of Foxglove's well-known schemas (by the topic's family)."""
        cid = self._channels.get(topic)
        if cid is None:
            family = "/" + topic.strip("/").split("/")[0]
            sid = self._schemas.get(family)
            if sid is None:
                schema = foxglove_scene.Scene.schemas()[family].get_schema()
                sid = self._w.register_schema(schema.name, schema.encoding, schema.data)
                self._schemas[family] = sid
            cid = self._w.register_channel(topic, "protobuf", sid)
            self._channels[topic] = cid
        return cid

    def _write(self, topic: str, t_s: float, payload: dict) -> None:
        self._queue.append((self._channel(topic), int(round(t_s * 1e9)), codec.dumps(payload)))

    def _drain(self) -> None:
        """Encode what is queued, hand it to the MCAP writer and flush the file."""
        add = self._w.add_message
        for cid, ns, data in self._queue:
            if type(data) is _FrameCopy:
                data = codec.tactile_json(data.t_s, data, data.reference)
            elif type(data) is not bytes:          # one of Foxglove's messages
                data = data.encode()
            add(cid, ns, data, ns)
        self._queue.clear()
        self._f.flush()

    @tacframe.hookimpl
    def tacframe_episode_start(self, info: dict) -> None:
        t0 = time.perf_counter()
        self._write("/meta", 0.0, info)
        if foxglove_scene.available():
            self._scene = foxglove_scene.Scene(foxglove_scene.roles_of(info))
        self.encode_s += time.perf_counter() - t0

    @tacframe.hookimpl
    def tacframe_cycle(self, record) -> None:
        t0 = time.perf_counter()
        t = record.t_s
        ns = int(round(t * 1e9))
        for f in record.frames:
            if f is None:
                continue
            self._queue.append((self._channel(f"/tactile/{f.sensor_id}"), ns,
                                _FrameCopy(t, f, self._reference(t, f))))
        g, a = record.grip, record.arm
        self._write("/state/gripper", t, {"t_s": t, "opening_mm": g.opening_mm, "force_n": g.force_n,
                                          "timestamp_s": g.timestamp_s, "fault": g.fault})
        self._write("/state/arm", t, {"t_s": t, "position_m": codec.vec(a.position_m),
                                      "rotation": codec.vec(a.rotation), "timestamp_s": a.timestamp_s,
                                      "fault": a.fault})
        p = record.pose
        self._write("/pose", t, {"t_s": t, "rotation": codec.vec(p.rotation), "slip_mm": p.slip_mm,
                                 "error_deg": record.error_deg, "timestamp_s": p.timestamp_s})
        c, ap = record.command, record.applied
        cmd = {"t_s": t, "cycle": record.cycle, "phase": record.phase, "hold": record.hold,
               "compute_us": record.compute_us}
        if c is not None:
            f = c.features
            self._write("/features", t, {"t_s": t, "s1_mm": codec.vec(f.s1_mm),
                                         "s1_tangential_mm": codec.vec(f.s1_tangential_mm),
                                         "slip_mm": f.slip_mm, "s2_mm": f.s2_mm, "loss": c.loss,
                                         "contact_count": f.contact_count})
            parts = {k: (codec.vec(v) if hasattr(v, "__len__") else v) for k, v in c.parts.items()}
            self._write("/actions", t, {"t_s": t, "plan": c.plan, **parts})
            cmd.update({"force_n": c.grip_force_n, "translate_m": codec.vec(c.translate_m),
                        "rotate_rpy_rad": codec.vec(c.rotate_rpy_rad), "speed_m_s": c.speed_m_s,
                        "applied": {"force_n": ap.grip_force_n,
                                    "translate_m": codec.vec(ap.translate_m),
                                    "rotate_rpy_rad": codec.vec(ap.rotate_rpy_rad),
                                    "speed_m_s": ap.speed_m_s, "clamped": list(ap.clamped)}})
        self._write("/command", t, cmd)
        if self._scene is not None:
            for topic, msg in self._scene.cycle(record):
                self._queue.append((self._foxglove_channel(topic), ns, msg))
        self._cycles += 1
        if self._cycles % FLUSH_CYCLES == 0:
            self._drain()
        self.encode_s += time.perf_counter() - t0

    def _reference(self, t: float, frame):
        """The sensor's reference positions when this frame's positions are exactly
        reference + displacements (a simulated gel), else None (a sensor that measures them)."""
        ref = self._refs.get(frame.sensor_id)
        if ref is None:
            ref = frame.extras.get("reference_mm")       # a driver that knows its reference
            ref = frame.positions_mm - frame.displacements_mm if ref is None else np.array(ref)
            if not _rebuilds(ref, frame):
                self._refs[frame.sensor_id] = False
                return None
            self._refs[frame.sensor_id] = ref
            self._write(f"/tactile_reference/{frame.sensor_id}", t,
                        {"sensor_id": frame.sensor_id, "reference_mm": codec.pack(ref)})
        elif ref is False:
            return None
        return ref if _rebuilds(ref, frame) else None

    @tacframe.hookimpl
    def tacframe_event(self, event: dict) -> None:
        t0 = time.perf_counter()
        self._write("/events", event["t_s"], event)
        if self._scene is not None:
            self._queue.append((self._foxglove_channel("/log"), int(round(event["t_s"] * 1e9)),
                                self._scene.log(event)))
        self.encode_s += time.perf_counter() - t0

    @tacframe.hookimpl
    def tacframe_episode_end(self, result: dict) -> None:
        t0 = time.perf_counter()
        self._write("/outcome", result.get("duration_s", 0.0), result)
        self.close()
        self.encode_s += time.perf_counter() - t0

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._drain()
            self._w.finish()
            self._f.close()


def _rebuilds(ref: np.ndarray, frame) -> bool:
    """reference + displacements == positions, bit for bit (NaN never equals: such a frame keeps
    its positions)."""
    d = frame.displacements_mm
    return ref.shape == d.shape == frame.positions_mm.shape and \
        bool(np.equal(ref + d, frame.positions_mm).all())


class _FrameCopy:
    """What :func:`codec.tactile_json` reads of a frame, with the arrays copied: the host may
    reuse its arrays after the hook returns. Positions are left out when ``reference`` stands in."""

    __slots__ = ("t_s", "sensor_id", "frame_index", "timestamp_s", "positions_mm",
                 "displacements_mm", "valid", "contact", "normals", "reference")

    def __init__(self, t_s: float, frame, reference):
        self.t_s, self.sensor_id = t_s, frame.sensor_id
        self.frame_index, self.timestamp_s = frame.frame_index, frame.timestamp_s
        self.positions_mm = None if reference is not None else frame.positions_mm.copy()
        self.displacements_mm = frame.displacements_mm.copy()
        self.valid = frame.valid.copy()
        self.contact = None if frame.contact is None else frame.contact.copy()
        self.normals = None if frame.normals is None else frame.normals.copy()
        self.reference = reference


class PlottingRecorder(McapRecorder):
    """Records, then draws ``png`` (tacframe_record.plot) when the episode ends. Without a
    recording path it records to a temporary file next to the PNG and removes it."""

    def __init__(self, path: str | None, png: str):
        self.png = Path(png)
        self.keep = path is not None
        super().__init__(path or str(self.png.with_suffix(".mcap.tmp")))

    @tacframe.hookimpl
    def tacframe_episode_end(self, result: dict) -> None:
        super().tacframe_episode_end(result)
        from tacframe_record.plot import plot
        try:
            plot(str(self.path), str(self.png))
        finally:
            if not self.keep:
                self.path.unlink(missing_ok=True)
