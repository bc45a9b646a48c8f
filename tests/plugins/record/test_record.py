"""Recording: exact round trip, replay with no mismatch, survival of SIGKILL, the plot."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import tacframe
from tacframe import config
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe_record.reader import read
from tacframe_record.replay import replay
from tacframe_record import codec


class Capture:
    def __init__(self):
        self.frames, self.commands = [], []

    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        self.frames.append([(f.sensor_id, f.positions_mm.copy(), f.displacements_mm.copy(),
                             f.valid.copy()) for f in record.frames])
        if record.command is not None:
            self.commands.append((record.command.grip_force_n, record.command.translate_m.copy()))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    m = default_manager()
    path = str(tmp_path_factory.mktemp("rec") / "contact.mcap")
    cfg = config.load("examples/sim-contact.yaml", m.registry, ["world.object=glue_bottle"],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    cap = Capture()
    result = Host(cfg, m, observers=m.observers_for({"record": path}) + [cap], quiet=True).run()
    return path, cap, result


def test_the_round_trip_is_exact(recorded):
    path, cap, result = recorded
    topics, complete = read(path)
    assert complete
    for role in ("tactile.left", "tactile.right"):
        msgs = topics[f"/tactile/{role}"]
        assert len(msgs) == len(cap.frames)
        k = [s for s, *_ in cap.frames[0]].index(role)
        for msg, frames in zip(msgs, cap.frames):
            _, pos, disp, valid = frames[k]
            assert np.array_equal(codec.unpack(msg["positions_mm"]), pos)
            assert np.array_equal(codec.unpack(msg["displacements_mm"]), disp)
            assert np.array_equal(codec.unpack(msg["valid"]), valid)
    commands = [c for c in topics["/command"] if "force_n" in c]
    assert [c["force_n"] for c in commands] == [f for f, _ in cap.commands]
    assert [c["translate_m"] for c in commands] == [list(map(float, t)) for _, t in cap.commands]
    assert topics["/outcome"][0]["outcome"] == result["outcome"]
    meta = topics["/meta"][0]
    assert meta["config"]["world"]["object"] == "glue_bottle" and "tacframe_version" in meta
    kinds = {e["kind"] for e in topics["/events"]}
    assert {"phase", "outcome", "probe", "update"} <= kinds


def test_replay_reproduces_every_command(recorded):
    path, _, _ = recorded
    r = replay(path)
    assert r["compared"] > 20 and r["mismatches"] == 0 and r["first_divergence"] is None


def test_replay_reports_where_a_changed_controller_diverges(recorded):
    path, _, _ = recorded
    r = replay(path, ["task.grip_force_n=9.0"])      # the controller starts from another grip
    assert r["mismatches"] > 0
    first = r["first_divergence"]
    assert first["recorded"]["force_n"] != first["replayed"]["force_n"]


def test_plot_draws_the_episode(recorded, tmp_path):
    from tacframe_record.plot import plot
    path, _, result = recorded
    out = tmp_path / "fig.png"
    info = plot(path, str(out))
    assert info["cycles"] == result["cycles"]         # every cycle, the waiting ones too
    assert 0 < info["commanded"] < info["cycles"]      # the early stops' cycles have none
    assert out.stat().st_size > 20_000
    assert all(info["series"][k] > 10 for k in ("error", "force", "S1", "S2"))
    assert info["series"]["probes"] > 0
    assert info["series"]["early_stops"] > 0          # the bottle stops early near its target
    assert info["series"]["d_lim"] > 10               # d_lim as used, cycle by cycle
    import matplotlib.image as mpimg
    img = mpimg.imread(out)
    assert img.shape[0] > 400 and img[..., :3].std() > 0.05     # not a blank canvas


def test_a_recording_survives_sigkill(testrig_path, rig_config, tmp_path):
    path = tmp_path / "killed.mcap"
    env = dict(os.environ, PYTHONPATH=str(testrig_path))
    proc = subprocess.Popen(
        [sys.executable, "-m", "tacframe", "run", str(rig_config()), "--record", str(path),
         "--set", "pose.rate_deg_s=0", "--set", "world.sleep_per_advance_s=0.002",
         "--set", "task.budget_s=1000", "--set", "task.stall_window_s=1000"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    deadline = time.time() + 30
    while time.time() < deadline and (not path.exists() or path.stat().st_size < 600_000):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    topics, complete = read(str(path))
    assert not complete and len(topics["/command"]) > 10
    # The mcap library's own stream reader opens it too, up to the last finished chunk.
    from mcap.exceptions import McapError
    from mcap.stream_reader import StreamReader
    n = 0
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f).records:
                n += type(rec).__name__ == "Message"
        except McapError:
            pass
    assert n > 50


def test_run_record_and_the_plot_and_replay_commands(tmp_path):
    rec = tmp_path / "air.mcap"
    r = subprocess.run([sys.executable, "-m", "tacframe", "run", "examples/sim-air.yaml", "--record",
                        str(rec), "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "tacframe", "replay", str(rec)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and "all identical" in r.stdout
    r = subprocess.run([sys.executable, "-m", "tacframe", "plot", str(rec), "-o",
                        str(tmp_path / "p.png")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and (tmp_path / "p.png").exists()


def test_a_driver_contact_mask_is_recorded():
    import json
    from tacframe.interfaces import TactileFrame
    d = np.zeros((4, 3))
    frame = TactileFrame("gel", 3, 0.5, d.copy(), d, np.ones(4, bool),
                         contact=np.array([True, False, True, False]))
    m = json.loads(codec.tactile_json(0.5, frame))
    assert codec.unpack(m["contact"]).tolist() == [True, False, True, False]
    plain = json.loads(codec.tactile_json(0.5, TactileFrame("t", 3, 0.5, d.copy(), d,
                                                             np.ones(4, bool))))
    assert "contact" not in plain


def test_normals_a_sensor_reports_are_recorded_and_replayed(tmp_path, monkeypatch):
    """A Tac3D with 3D_Normals hands the controller its normals (the contact normal n); a
    recording without them would replay other commands."""
    import dataclasses
    import tacframe_record.replay as replay_module
    from tacframe.interfaces import TactileFrame
    from tacframe_pybullet import drivers
    measure = drivers.SimTactileSensor.measure
    tilted = np.array([np.sin(0.3), 0.0, np.cos(0.3)])      # 17° off the pad's normal

    def with_normals(self, t):
        f = measure(self, t)
        return dataclasses.replace(f, normals=np.tile(tilted, (len(f.displacements_mm), 1)))
    monkeypatch.setattr(drivers.SimTactileSensor, "measure", with_normals)
    m = default_manager()
    path = str(tmp_path / "normals.mcap")
    cfg = config.load("examples/sim-contact.yaml", m.registry, ["world.object=glue_bottle"],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    Host(cfg, m, observers=m.observers_for({"record": path}), quiet=True).run()
    topics, _ = read(path)
    assert np.array_equal(codec.unpack(topics["/tactile/tactile.left"][5]["normals"])[0], tilted)
    assert replay(path)["mismatches"] == 0
    # The normals matter: a replay that drops them diverges.
    monkeypatch.setattr(replay_module, "TactileFrame",
                        lambda *a, normals=None, **k: TactileFrame(*a, **k))
    assert replay(path)["mismatches"] > 0


@pytest.mark.parametrize("payload", [
    {"a": 1.0, "b": [0.1, 2.5e-17, -3.0], "c": None, "d": "x", "e": True, "f": 7},
    {"force_n": float("nan"), "fault": "stale"},
    {"x": [1.0, float("inf"), -float("inf")], "y": None},
    {"nested": {"v": np.float64(0.30000000000000004), "n": np.int64(3)}},
])
def test_dumps_reads_back_exactly(payload):
    import json
    import math
    back = json.loads(codec.dumps(payload))

    def same(a, b):
        if isinstance(a, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        if isinstance(a, (list, tuple)):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
        if isinstance(a, float) and math.isnan(a):
            return isinstance(b, float) and math.isnan(b)
        return a == b and type(b) in (type(a), float, int, bool) 
    assert same(payload, back), (payload, back)
