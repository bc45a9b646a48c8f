"""The host: lifecycle and shutdown order, faults, signals, the watchdog, clamps, observers."""
import json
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
from tacframe.safety import SafetyLimits

OPEN_ORDER = ["open world", "open gripper", "open arm", "open tactile.left", "open tactile.right",
              "open pose"]


def host_for(manager, path, overrides=(), observers=()):
    cfg = config.load(path, manager.registry, overrides, task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    return Host(cfg, manager, observers=list(observers), quiet=True)


def journal():
    import tacframe_testrig_mod
    return list(tacframe_testrig_mod.JOURNAL)


def closes(j):
    return [e for e in j if e.startswith("close")]


def test_a_successful_episode_opens_and_closes_in_order(manager, rig_config):
    h = host_for(manager, rig_config())
    result = h.run()
    assert result["outcome"] == "success" and result["final_error_deg"] < 5
    j = journal()
    assert j[:6] == OPEN_ORDER
    assert j.index("stop arm") < j.index("close pose")
    assert [c.split(" holding")[0] for c in closes(j)] == [
        "close pose", "close tactile.right", "close tactile.left", "close arm", "close gripper",
        "close world"]
    assert "release" not in j


def test_an_injected_device_fault_aborts_keeps_the_grip_and_closes_in_reverse(manager, rig_config):
    h = host_for(manager, rig_config(), ["gripper.fault_at_s=0.5", "pose.rate_deg_s=0"])
    result = h.run()
    assert result["outcome"] == "aborted" and "injected overcurrent" in result["reason"]
    j = journal()
    assert "release" not in j
    grip_close = next(e for e in j if e.startswith("close gripper"))
    assert float(grip_close.split("holding ")[1].split(" N")[0]) > 0.5   # still holding
    assert j.index("stop arm") < j.index(grip_close)
    assert closes(j)[0] == "close pose" and closes(j)[-1] == "close world"
    assert any(e["kind"] == "fault" for e in h.events)


def test_an_exception_in_a_driver_is_an_abort_with_a_clean_shutdown(manager, rig_config):
    h = host_for(manager, rig_config(), ["world.raise_at_s=0.3", "pose.rate_deg_s=0"])
    result = h.run()
    assert result["outcome"] == "aborted" and "injected exception" in result["reason"]
    assert closes(journal())[-1] == "close world" and "release" not in journal()


def test_run_cli_json_contract_and_exit_codes(run_cli, rig_config):
    r = run_cli("run", rig_config(), "--json", "--seed", "7")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("outcome", "reason", "final_error_deg", "max_slip_mm", "cycles", "duration_s",
                "wall_s", "scenario", "ablation", "seed", "timing"):
        assert key in out
    assert out["seed"] == 7 and out["outcome"] == "success"
    assert {"cycle_us_p50", "cycle_us_p99"} <= set(out["timing"])
    assert "grasp" not in out              # a world that planned no grasp reports none
    r = run_cli("run", rig_config(), "--json", "--set", "pose.rate_deg_s=0",
                "--set", "task.stall_window_s=1")
    assert r.returncode == 1 and json.loads(r.stdout)["outcome"] == "stopped"
    r = run_cli("run", rig_config(), "--json", "--set", "gripper.fault_at_s=0.2")
    assert r.returncode == 3 and json.loads(r.stdout)["outcome"] == "aborted"


def test_run_prints_measurements_only_for_an_episode_that_ran(run_cli, rig_config):
    """An episode aborted before its first cycle measured nothing: its line is the outcome and
    the reason alone; one that ran gives the error, the slip, the cycles and the times."""
    r = run_cli("run", rig_config(), "--set", "world.raise_at_s=0")
    assert r.returncode == 3
    assert r.stdout.splitlines()[0] == ("aborted: RuntimeError: injected exception in "
                                        "world.advance"), r.stdout
    r = run_cli("run", rig_config(), "--set", "gripper.fault_at_s=0.2")
    assert r.returncode == 3 and r.stdout.startswith("aborted: ")
    assert " cycles, " in r.stdout.splitlines()[0] and "(final error " in r.stdout


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_interrupts_with_a_clean_shutdown(testrig_path, rig_config, tmp_path, sig):
    jpath = tmp_path / "journal.txt"
    env = dict(os.environ, PYTHONPATH=str(testrig_path), TESTRIG_JOURNAL=str(jpath))
    proc = subprocess.Popen(
        [sys.executable, "-m", "tacframe", "run", str(rig_config()), "--json",
         "--set", "pose.rate_deg_s=0", "--set", "world.sleep_per_advance_s=0.005",
         "--set", "task.budget_s=1000", "--set", "task.stall_window_s=1000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 20
    while time.time() < deadline and not (jpath.exists() and "open pose" in jpath.read_text()):
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err
    assert json.loads(out)["outcome"] == "interrupted"
    j = jpath.read_text().splitlines()
    assert j[:6] == OPEN_ORDER
    assert "release" not in j and "stop arm" in j
    assert [c.split(" holding")[0] for c in closes(j)] == [
        "close pose", "close tactile.right", "close tactile.left", "close arm", "close gripper",
        "close world"]


def test_the_watchdog_holds_within_three_periods_of_a_stale_sensor(manager, rig_config):
    h = host_for(manager, rig_config(), ["tactile.right.stale_after_s=1.0", "pose.rate_deg_s=0",
                                         "host.hold_timeout_s=0.5"])
    result = h.run()
    hold = next(e for e in h.events if e["kind"] == "watchdog")
    period = 1 / 30
    # The last new frame is at t=1.0; stale means older than 3 periods; detection is per cycle.
    assert 1.0 + 3 * period <= hold["t_s"] <= 1.0 + 4 * period + 1e-9
    assert result["outcome"] == "aborted" and "safe hold" in result["reason"]
    arm = h.rig.drivers["arm"]
    moves_after = [m for m in arm.moves]
    assert len(moves_after) <= round(hold["t_s"] * 30) + 1   # nothing moved during the hold
    assert "release" not in journal()


def test_the_watchdog_holds_on_an_invalid_sensor_and_resumes(manager, rig_config, tmp_path):
    h = host_for(manager, rig_config(), ["tactile.left.invalid_after_s=0.4", "pose.rate_deg_s=0",
                                         "host.hold_timeout_s=0.3"])
    result = h.run()
    kinds = [e for e in h.events if e["kind"] == "watchdog"]
    assert kinds and kinds[0]["detail"]["hold"] is True and "invalid" in kinds[0]["detail"]["reason"]
    assert abs(kinds[0]["t_s"] - 0.4) <= 1 / 30 + 1e-9
    assert result["outcome"] == "aborted"


def test_the_watchdog_finds_stale_and_invalid_frames_holds_and_releases():
    from types import SimpleNamespace
    from tacframe.errors import DriverError
    from tacframe.safety import Watchdog

    def frame(index, valid=True):
        return SimpleNamespace(frame_index=index, valid=np.array([valid, False]))
    w = Watchdog(2, 0.0, stale_s=0.1, timeout_s=0.3)
    assert w.check(0.0, [frame(1), frame(1)]) is None
    assert w.check(0.1, [frame(1), frame(2)]) is None              # 0.1 s old: not yet stale
    assert w.check(0.15, [frame(1), frame(3)]) == "tactile sensor 0 stale"
    assert w.check(0.2, [frame(2), frame(4, valid=False)]) == "tactile sensor 1 invalid"
    assert w.check(0.2, [None, frame(5)]) == "tactile sensor 0 stale"
    assert w.hold(0.2, "x") is True and w.holding and w.hold(0.4, "x") is False
    assert w.release() is True and not w.holding and w.release() is False
    # A new hold counts its own time: the earlier one does not bring its timeout closer.
    assert w.hold(0.6, "x") is True and w.hold(0.85, "x") is False
    with pytest.raises(DriverError, match="safe hold for more than 0.3 s: x"):
        w.hold(0.95, "x")


def test_safety_limits_clamp_every_command():
    safety = {"grip_force_n": [1.0, 10.0], "max_speed_m_s": 0.03, "max_rotation_deg_per_cycle": 3.0,
              "workspace_m": {"min": [-0.1, -0.1, 0.0], "max": [0.1, 0.1, 0.5]}}
    lim = SafetyLimits(safety, 0.1)
    a = lim.apply(50.0, np.array([0.01, 0.0, 0.0]), np.radians([5.0, -1.0, -9.0]), np.zeros(3) + 0.05)
    assert a.grip_force_n == 10.0
    assert np.isclose(np.linalg.norm(a.translate_m), 0.003) and np.isclose(a.speed_m_s, 0.03)
    assert np.allclose(np.degrees(a.rotate_rpy_rad), [3.0, -1.0, -3.0])
    assert set(a.clamped) == {"force", "speed", "rotation"}
    a = lim.apply(-1.0, np.array([0.0, 0.0, -0.003]), np.zeros(3), np.array([0.0, 0.0, 0.001]))
    assert a.grip_force_n == 1.0 and np.allclose(a.translate_m, [0, 0, -0.001])
    assert "workspace" in a.clamped
    a = lim.apply(float("nan"), np.array([np.nan, 0, 0]), np.array([np.inf, 0, 0]), np.zeros(3) + 0.05)
    assert a.grip_force_n == 1.0 and not np.isnan(a.translate_m).any() and np.isfinite(a.rotate_rpy_rad).all()


class Recorder:
    def __init__(self):
        self.cycles, self.ends, self.starts, self.events = [], [], [], []

    @tacframe.hookimpl
    def tacframe_episode_start(self, info):
        self.starts.append(info)

    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        self.cycles.append((record.cycle, record.t_s, record.applied.grip_force_n if record.applied else None))

    @tacframe.hookimpl
    def tacframe_event(self, event):
        self.events.append(event["kind"])

    @tacframe.hookimpl
    def tacframe_episode_end(self, result):
        self.ends.append(result)


class Raiser:
    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        raise RuntimeError("observer bug")


def test_observers_get_every_cycle_and_the_result(manager, rig_config):
    rec = Recorder()
    h = host_for(manager, rig_config(), observers=[rec, Raiser()])
    result = h.run()
    assert result["outcome"] == "success"
    assert len(rec.cycles) == result["cycles"] and rec.ends == [result]
    assert rec.starts[0]["seed"] == 0 and "config" in rec.starts[0]
    assert "phase" in rec.events and "outcome" in rec.events and "observer_error" in rec.events
    assert [c[0] for c in rec.cycles] == list(range(1, result["cycles"] + 1))


def test_lockstep_is_deterministic(manager, rig_config):
    a = host_for(manager, rig_config(), ["tactile.left.shear_mm=0.3"]).run()
    b = host_for(manager, rig_config(), ["tactile.left.shear_mm=0.3"]).run()
    for k in ("outcome", "final_error_deg", "cycles", "duration_s", "final_force_n"):
        assert a[k] == b[k]


def test_probe_reports_each_driver_and_accepts_a_partial_config(run_cli, rig_config):
    r = run_cli("probe", rig_config(), "--frames", "3", "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)["drivers"]
    left = rep["tactile.left"]["samples"]
    assert len(left) == 3 and [s["index"] for s in left] == sorted({s["index"] for s in left})
    assert {"index", "timestamp_s", "markers", "valid", "mean_displacement_mm", "S1_mm",
            "S2_mm"} <= set(left[0])
    assert left[0]["markers"] == 400 and len(left[0]["mean_displacement_mm"]) == 3
    assert set(rep["gripper"]["samples"][0]) >= {"force_n", "opening_mm"}
    assert "position_m" in rep["arm"]["samples"][0] and "rotation" in rep["pose"]["samples"][0]
    partial = rig_config("world: {driver: clock}\ntactile:\n  left: {driver: pattern, "
                         "R_HC: [[1,0,0],[0,1,0],[0,0,1]], shear_mm: 0.2}\n", name="partial.yaml")
    r = run_cli("probe", partial, "--frames", "2")
    assert r.returncode == 0, r.stderr
    assert "tactile.left (pattern):" in r.stdout and "S1_mm=[0.2" in r.stdout


def test_probe_says_how_much_of_its_load_each_patch_carries_as_shear(run_cli, rig_config):
    # The pattern sensor indents every marker 0.2 mm and shears it shear_mm along x: the patch
    # covers the whole face, centred, and carries shear / indentation of its load as shear.
    for shear_mm, ratio in ((0.05, 0.25), (0.0, 0.0)):
        cfg = rig_config("world: {driver: clock}\ntactile:\n  left: {driver: pattern, "
                         f"R_HC: [[1,0,0],[0,1,0],[0,0,1]], shear_mm: {shear_mm}}}\n",
                         name="shear.yaml")
        r = run_cli("probe", cfg, "--frames", "1", "--json")
        assert r.returncode == 0, r.stderr
        s = json.loads(r.stdout)["drivers"]["tactile.left"]["samples"][0]
        assert s["contact_markers"] == 400
        assert s["patch_centre_mm"] == pytest.approx([0.0, 0.0], abs=1e-9)
        assert s["shear_ratio"] == pytest.approx(ratio, abs=1e-9)


def test_the_record_says_how_much_of_its_load_each_pad_carries_as_shear_at_the_start(
        manager, rig_config):
    res = host_for(manager, rig_config(), ["tactile.left.shear_mm=0.05"]).run()
    assert res["settle"]["shear_ratio"] == pytest.approx([0.25, 0.0], abs=1e-4)


def test_paced_mode_follows_the_sensors_in_real_time(manager, rig_config):
    import time as _time
    h = host_for(manager, rig_config(), ["world.driver=wall", "pose.rate_deg_s=40"])
    t0 = _time.monotonic()
    result = h.run()
    wall = _time.monotonic() - t0
    assert not h.lockstep and result["outcome"] == "success"
    # Success at 15° of 20° (within 5°): 15° at 40°/s is 0.375 s of real time, about 11 cycles
    # at 30 Hz, one per new frame (fewer when a loaded machine makes the loop miss frames).
    assert 0.3 < wall < 15.0 and 3 <= result["cycles"] <= 16
    assert result["duration_s"] == pytest.approx(0.375, abs=0.25)


@pytest.mark.parametrize("hold, expected_n", [(None, 20.0), (7.0, 7.0), (50.0, 20.0)])
def test_after_the_stop_the_grip_holds_at_the_safety_maximum_or_as_set(manager, rig_config, hold,
                                                                        expected_n):
    """A turning object slips at kinetic friction, below the static friction that held it: the
    hold squeezes as hard as ``safety.grip_force_n`` allows, unless ``task.hold_force_n`` says
    otherwise (within the range)."""
    sets = [] if hold is None else [f"task.hold_force_n={hold}"]
    h = host_for(manager, rig_config(), sets)
    assert h.run()["outcome"] == "success"
    assert tuple(h.cfg.safety["grip_force_n"])[1] == 20.0
    assert h.rig.get("gripper").commands[-1] == expected_n


def test_after_the_success_the_method_goes_on_toward_the_target(manager, rig_config):
    """The object turns at 10°/s toward 20°: the success is scored on entering the window, at 15°
    (1.5 s), and the method goes on to within ``task.stop_within_deg`` of the target (2.5°, at
    1.75 s); the paper's stop (null) ends the phase at the success."""
    paper = host_for(manager, rig_config(), ["task.stop_within_deg=null"]).run()
    going = host_for(manager, rig_config()).run()
    assert paper["reason"] == going["reason"] and paper["reason"].startswith("error 4.")
    assert "went_on" not in paper["phases"][0]
    went_on = going["phases"][0]["went_on"]
    assert went_on["s"] == pytest.approx(0.25, abs=0.034)
    assert going["final_error_deg"] < 2.5 <= paper["final_error_deg"] - 2.0
    # The ramp never stops turning: neither is held.
    assert not paper["held"] and not going["held"]
    assert "still turning" in going["phases"][0]["held_reason"]


def test_run_says_how_far_the_method_went_on(run_cli, rig_config):
    r = run_cli("run", rig_config())
    assert r.returncode == 0, r.stderr
    line = r.stdout.splitlines()[0]
    assert line.startswith("success: error 4.")
    assert "; went on 0.2" in line and "s toward the target: within 2.5° of the target" in line
    assert line.index("went on") < line.index("; held: no (still turning")


def test_an_object_dropped_while_going_on_ends_the_task(manager, rig_config):
    """The success of the first phase is its score; the slip that follows while the method goes
    on loses the object, so there is no hold and no second phase."""
    two = rig_config(
        "world: {driver: clock}\n"
        "tactile:\n"
        "  left: {driver: pattern, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}\n"
        "  right: {driver: pattern, R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}\n"
        "gripper: {driver: ideal}\narm: {driver: ideal}\n"
        "pose: {driver: ramp, rate_deg_s: 10.0, slip_at_s: 1.6}\n"
        "task:\n  budget_s: 10\n  phases:\n"
        "    - {scenario: contact, target_deg: 20}\n"
        "    - {scenario: contact, target_deg: 20}\n"
        "host:\n  settle_s: 0.0\n")
    result = host_for(manager, two).run()
    assert [ph["outcome"] for ph in result["phases"]] == ["success"]
    phase = result["phases"][0]
    assert not phase["held"] and "hold_max_error_deg" not in phase
    assert phase["held_reason"].startswith("going on toward the target after the success: "
                                           "slipped: dropped")
    assert result["outcome"] == "slipped" and result["failure_modes"] == ["SL"]
    assert result["reason"].startswith("after phase 0's success: slipped: dropped")
    assert not result["held"]
