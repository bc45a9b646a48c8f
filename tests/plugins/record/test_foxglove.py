"""A recording opens in Foxglove's 3D panel: Foxglove's well-known channels (transforms, marker
clouds, S1 arrows, logs) carry the SDK's schemas and decode to what the episode did."""
import math

import numpy as np
import pytest

from tacframe import config
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager

messages = pytest.importorskip("foxglove.messages", reason="the viz extra (foxglove-sdk)")
descriptor_pb2 = pytest.importorskip("google.protobuf.descriptor_pb2", reason="protobuf")


def _decoder(schema_data: bytes, name: str):
    from google.protobuf import descriptor_pool, message_factory
    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(schema_data).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from mcap.reader import make_reader
    m = default_manager()
    path = tmp_path_factory.mktemp("fx") / "air.mcap"
    cfg = config.load("examples/sim-air.yaml", m.registry, ["world.object=glue_bottle"],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    result = Host(cfg, m, observers=m.observers_for({"record": str(path)}), quiet=True).run()
    by_topic = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            by_topic.setdefault(channel.topic, []).append((schema, channel, message))
    return result, by_topic, str(path)


def test_the_well_known_channels_carry_the_sdk_schemas(recording):
    result, by_topic, _ = recording
    expect = {"/tf": messages.FrameTransforms, "/markers/tactile.left": messages.PointCloud,
              "/markers/tactile.right": messages.PointCloud, "/s1/tactile.left": messages.SceneUpdate,
              "/log": messages.Log}
    for topic, cls in expect.items():
        schema, channel, _ = by_topic[topic][0]
        sdk = cls.get_schema()
        assert (schema.name, schema.encoding, channel.message_encoding) == \
            (sdk.name, "protobuf", "protobuf")
        assert schema.data == sdk.data
    assert len(by_topic["/tf"]) == result["cycles"]


def test_the_transforms_place_the_hand_the_pads_and_the_object(recording):
    _, by_topic, _ = recording
    schema, _, message = by_topic["/tf"][-1]
    tf = _decoder(schema.data, schema.name).FromString(message.data)
    frames = {t.child_frame_id: t for t in tf.transforms}
    assert set(frames) == {"hand", "tactile.left", "tactile.right", "object"}
    assert frames["hand"].parent_frame_id == "world" and frames["object"].parent_frame_id == "hand"
    left, right = frames["tactile.left"].translation, frames["tactile.right"].translation
    # the pads face each other across the hand's y axis, the object's width apart (32 mm)
    assert left.y > 0 > right.y and (left.y - right.y) * 1000 == pytest.approx(32, abs=3)
    q = frames["object"].rotation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-6)


def test_the_marker_cloud_has_every_marker_and_the_log_the_outcome(recording):
    _, by_topic, _ = recording
    # The first cycle's frame, where the grasp has barely sheared the gel: the markers lie on
    # their grid.
    schema, _, message = by_topic["/markers/tactile.left"][0]
    cloud = _decoder(schema.data, schema.name).FromString(message.data)
    assert cloud.frame_id == "tactile.left" and len(cloud.data) == 400 * cloud.point_stride
    xyz = np.frombuffer(cloud.data, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                                           ("rgba", "4u1")])
    assert np.ptp(xyz["x"]) == pytest.approx(0.0228, abs=1e-3)     # 20 markers at 1.2 mm
    schema, _, _ = by_topic["/log"][0]
    Log = _decoder(schema.data, schema.name)
    texts = [Log.FromString(m.data).message for _, _, m in by_topic["/log"]]
    assert any(t.startswith("outcome: ") and "success" in t for t in texts)


@pytest.mark.slow
def test_live_serves_the_transforms_to_a_websocket_client(tmp_path):
    """`tacframe run --live PORT` in a subprocess; a client speaking Foxglove's WebSocket
    protocol subscribes to /tf and receives FrameTransforms with the hand in them, one for
    every control cycle: consecutive stamps are one 30 Hz period apart."""
    import asyncio
    import json
    import socket
    import struct
    import subprocess
    import sys
    websockets = pytest.importorskip("websockets", reason="the test extra (websockets)")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # A long episode, so that a client on a loaded machine has time to connect: without the
    # task-oriented action the grip never falls, the object neither turns nor drops, and the
    # episode lasts its 60 s stall window.
    proc = subprocess.Popen([sys.executable, "-m", "tacframe", "run", "examples/sim-air.yaml",
                             "--live", str(port), "--set", "task.ablation=NTO",
                             "--set", "task.stall_window_s=60", "--set", "task.budget_s=60"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    async def transforms(count: int):
        for _ in range(200):                      # the server starts with the episode
            try:
                ws = await websockets.connect(f"ws://127.0.0.1:{port}",
                                              subprotocols=["foxglove.sdk.v1",
                                                            "foxglove.websocket.v1"])
                break
            except OSError:
                await asyncio.sleep(0.05)
        else:
            raise AssertionError("no server on the port")
        got = []
        async with ws:
            channel = None
            while len(got) < count:
                msg = await asyncio.wait_for(ws.recv(), 30)
                if isinstance(msg, str):
                    data = json.loads(msg)
                    if data.get("op") == "advertise" and channel is None:
                        tf = [c for c in data["channels"] if c["topic"] == "/tf"]
                        if tf:
                            channel = tf[0]
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                                {"id": 7, "channelId": channel["id"]}]}))
                    elif data.get("op") == "status" and data.get("level", 0) >= 2:
                        raise AssertionError(f"the server says: {data.get('message')}")
                elif msg[0] == 1:                  # message data: op, subscription, time, payload
                    got.append((struct.unpack_from("<I", msg, 1)[0], msg[13:]))
        return channel, got
    try:
        channel, got = asyncio.run(transforms(10))
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    assert channel["schemaName"] == "foxglove.FrameTransforms"
    assert all(sub == 7 for sub, _ in got)
    FrameTransforms = _decoder(messages.FrameTransforms.get_schema().data, "foxglove.FrameTransforms")
    decoded = [FrameTransforms.FromString(payload).transforms for _, payload in got]
    assert {"hand", "object", "tactile.left", "tactile.right"} <= {t.child_frame_id
                                                                  for t in decoded[0]}
    stamps = [t[0].timestamp.seconds + t[0].timestamp.nanos * 1e-9 for t in decoded]
    assert np.diff(stamps) == pytest.approx(np.full(len(stamps) - 1, 1 / 30), abs=1e-6)


def test_the_shipped_layout_is_the_sdks_and_plots_what_a_recording_has(recording):
    import json
    from pathlib import Path
    from tacframe_record.foxglove_layout import build
    from tacframe_record.reader import read
    shipped = Path(__file__).resolve().parents[3] / "examples" / "foxglove-layout.json"
    assert shipped.read_text().strip() == build().to_json()
    layout = json.loads(shipped.read_text())

    def panels(node):
        if node.get("type") == "panel":
            yield node
        for item in node.get("items", []):
            yield from panels(item["content"])
    found = list(panels(layout["content"]))
    assert {"ThreeDee", "Plot", "Log"} <= {p["panelType"] for p in found}
    paths = [s["value"] for p in found if p["panelType"] == "Plot" for s in p["config"]["paths"]]
    topics, _ = read(recording[2])
    for path in paths:
        topic, field = path.rsplit(".", 1)
        assert any(field in m for m in topics[topic]), path


def test_live_paces_a_simulated_episode_to_the_speed_asked(tmp_path):
    """A simulated episode with a live view runs at --live-speed times real time (here 1x), not
    as fast as it can (a lower bound, which the sleeps give on any machine); 0 leaves it
    unpaced; a negative speed is a usage error."""
    import json
    import socket
    import subprocess
    import sys
    pytest.importorskip("foxglove", reason="needs the viz extra")

    def run(*args):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        out = subprocess.run([sys.executable, "-m", "tacframe", "run", "examples/sim-air.yaml",
                              "--live", str(port), "--json", "--quiet", *args],
                             capture_output=True, text=True, timeout=300)
        return out.returncode, (json.loads(out.stdout) if out.stdout.strip() else None), out
    code, paced, _ = run("--live-speed", "1")
    assert code == 0
    # The control cycles are paced (30 Hz); the grasp before them and the held check after the
    # success send none.
    cycles_s = (paced["cycles"] - 1) / 30.0
    assert paced["wall_s"] >= 0.95 * cycles_s
    code, free, _ = run("--live-speed", "0")
    assert code == 0 and free["outcome"] == paced["outcome"]
    # Whether the view paces is its own decision, told apart without timing the machine (an
    # unpaced episode is only as fast as the machine is): speed 0 leaves a simulated episode
    # unpaced, and a real rig, not in lock-step, is never paced.
    from tacframe_record.live import LiveView
    for speed, lockstep, paces in ((1.0, True, True), (0.0, True, False), (1.0, False, False)):
        view = LiveView(0, speed)
        view.tacframe_episode_start({"config": {}, "lockstep": lockstep})
        assert view._paced is paces, (speed, lockstep)
        view.tacframe_episode_end({})
    code, _, out = run("--live-speed", "-1")
    assert code == 2 and "--live-speed" in out.stderr
