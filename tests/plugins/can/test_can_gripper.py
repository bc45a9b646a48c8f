"""The CiA 402 gripper driver against the simulated device, on python-can's virtual bus."""
import contextlib
import itertools
import time

import canopen
import pytest

from tacframe import DeviceFault, DriverError
from tacframe.registry import DriverContext
from tacframe_can import od as O
from tacframe_can.device import SimGripperDevice
from tacframe_can.driver import CanGripper
from tacframe_can.plugin import GRIPPER_PARAMS
from tacframe.params import validate_params

_channels = itertools.count()


@pytest.fixture(params=["pdo", "sdo-only"])
def bus(request):
    """A fresh virtual channel with the simulated device on its own Network; every test runs
    against a device that offers PDOs and one that is SDO only."""
    channel = f"test-{next(_channels)}"
    net = canopen.Network()
    net.connect(interface="virtual", channel=channel, receive_own_messages=False)
    made = []

    def device(**kw):
        kw.setdefault("pdo", request.param == "pdo")
        d = SimGripperDevice(net, 1, **kw).start()
        made.append(d)
        return d
    yield channel, device
    for d in made:
        d.stop()
    net.disconnect()


def gripper(channel, **over):
    params = validate_params(GRIPPER_PARAMS, {"channel": channel, **over}, "gripper")
    g = CanGripper(params, DriverContext(role="gripper"))
    return g


@contextlib.contextmanager
def opened(channel, **over):
    """The driver, opened; closed on the way out whatever the test asserted."""
    g = gripper(channel, **over)
    try:
        g.open()
        yield g
    finally:
        g.close()


def wait(fn, timeout=6.0):     # generous: a loaded CI machine slows the device's 1 kHz thread
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if fn():
            return True
        time.sleep(0.005)
    return False


@pytest.mark.parametrize("start", ["switch-on disabled", "ready to switch on", "switched on",
                                   "operation enabled"])
def test_bring_up_from_each_starting_state(bus, start):
    channel, device = bus
    dev = device()
    dev._set(0x6061, O.PROFILE_TORQUE)
    dev._status(O.STATUS[start])
    with opened(channel) as g:
        assert dev.state == "operation enabled" and dev.get(0x6061) == 4
        assert dev.get(0x1017) == 50 and dev.get(0x1016, 1) == (100 << 16) | 300


def test_a_faulted_device_is_reported_not_reset(bus):
    channel, device = bus
    dev = device()
    dev.inject("overcurrent")
    g = gripper(channel)
    with pytest.raises(DeviceFault, match="0x2310 .*overcurrent.*reset it explicitly"):
        g.open()
    g.close()
    assert dev.state == "fault"


def test_refusing_to_enable_names_the_stuck_state(bus):
    channel, device = bus
    dev = device()
    dev.inject("refuse_enable")
    g = gripper(channel, state_timeout_s=0.1)
    with pytest.raises(DriverError, match="stuck in 'switched on' after controlword 0x0F"):
        g.open()
    g.close()


def test_force_tracks_the_command_through_the_calibration(bus):
    channel, device = bus
    dev = device(tau_s=0.02)
    with opened(channel) as g:
        g.set_force(6.0)
        assert wait(lambda: dev.get(0x6071) == 300)     # 6 N / 0.02 N per per mille
        assert wait(lambda: abs(g.state().force_n - 6.0) < 0.05)
        s = g.state()
        assert s.opening_mm == pytest.approx(40.0, abs=0.05) and s.fault is None


def test_force_is_clamped_before_encoding_and_checked_on_the_bus(bus):
    channel, device = bus
    dev = device(max_torque_permille=800)
    with opened(channel, force_range_n=[0.5, 30.0]) as g:
        g.set_force(100.0)                  # 30 N -> 1500 per mille -> the drive's 800 max
        assert wait(lambda: dev.get(0x6071) == 800)
        g.set_force(-5.0)                   # below the range: 0.5 N
        assert wait(lambda: dev.get(0x6071) == 25)


def test_device_fault_then_report_then_explicit_reset(bus):
    channel, device = bus
    dev = device()
    with opened(channel) as g:
        g.set_force(5.0)
        assert wait(lambda: g.state().force_n > 4.9)
        dev.inject("overcurrent")
        assert wait(lambda: "overcurrent" in (g.state().fault or ""))   # next TPDO, or SDO
        assert g.state().force_n > 4.9                     # the grip is kept through the fault
        dev.clear("overcurrent")
        g.fault_reset()
        assert dev.state == "operation enabled"
        assert wait(lambda: g.state().fault is None)


def test_heartbeat_loss_in_both_directions(bus):
    channel, device = bus
    dev = device()
    with opened(channel, heartbeat_ms=20, host_heartbeat_ms=20, host_loss_timeout_ms=100) as g:
        g.set_force(4.0)
        assert wait(lambda: g.device_heartbeat_t is not None)
        dev.inject("lost_heartbeat")                        # the device goes quiet
        assert wait(lambda: "heartbeat lost" in (g.state().fault or ""), 6.0)
    # closed: we go quiet too
    assert wait(lambda: dev.get(0x603F) == 0x8130, 6.0)    # the device saw host loss
    time.sleep(0.1)
    assert dev.torque > 150                                # and kept holding 4 N (200 per mille)


def test_a_device_that_never_answers_times_out_naming_node_and_object(bus):
    channel, _ = bus                                       # no device on the bus
    g = gripper(channel, sdo_timeout_s=0.05)
    with pytest.raises(DriverError, match=r"no answer from node 1, object 0x1017"):
        g.open()
    g.close()


def test_sdo_aborts_are_surfaced_with_their_meaning(bus):
    channel, device = bus
    device(with_max_torque=False)                # a drive without the optional 0x6072
    g = gripper(channel)
    try:
        g.open()                                 # open copes: the limit defaults to 1000
        assert g.max_torque == 1000
        with pytest.raises(DriverError, match=r"0x06020000 \(object does not exist\) at node 1, "
                                              r"object 0x6072"):
            g._sdo(0x6072)
    finally:
        g.close()


def test_the_grip_is_held_on_close(bus):
    channel, device = bus
    dev = device()
    g = gripper(channel)
    g.open()
    g.set_force(8.0)
    assert wait(lambda: dev.torque > 395)
    g.close()
    # Our heartbeat stopped with close: the device flags host loss and keeps holding.
    assert wait(lambda: dev.get(0x603F) == 0x8130)
    time.sleep(0.1)
    assert dev.torque > 395 and dev.get(0x6071) == 400


def test_release_is_the_only_way_to_open(bus):
    channel, device = bus
    dev = device()
    with opened(channel) as g:
        g.set_force(3.0)
        g.release()
        assert wait(lambda: g.state().opening_mm > 45.0)


def test_the_grip_is_held_when_a_run_is_interrupted(tmp_path, testrig_path):
    """A whole `tacframe run` with the CAN gripper in a subprocess, interrupted by SIGINT: the
    device, in this process across udp_multicast, still holds the commanded torque."""
    import os
    import signal
    import subprocess
    import sys
    group = f"239.74.163.{100 + next(_channels) % 100}"
    net = canopen.Network()
    net.connect(interface="udp_multicast", channel=group)
    dev = SimGripperDevice(net, 1).start()
    cfg = tmp_path / "rig.yaml"
    cfg.write_text(f"""
world: {{driver: can_bus, interface: udp_multicast, channel: "{group}"}}
tactile:
  left: {{driver: pattern, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}}
  right: {{driver: pattern, R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}}
gripper: {{driver: can_cia402, node_id: 1}}
arm: {{driver: ideal}}
pose: {{driver: ramp, rate_deg_s: 0.0}}
task: {{scenario: contact, target_deg: 20, grip_force_n: 6.0, budget_s: 1000, stall_window_s: 1000}}
host: {{settle_s: 0.0}}
""")
    env = dict(os.environ, PYTHONPATH=str(testrig_path))
    proc = subprocess.Popen([sys.executable, "-m", "tacframe", "run", str(cfg), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert wait(lambda: dev.state == "operation enabled" and dev.torque > 250, 20.0), \
            proc.stderr.read() if proc.poll() is not None else "device never enabled"
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 130, err
        held = dev.get(0x6071)
        time.sleep(0.3)
        assert held >= 295 and dev.get(0x6071) == held and dev.torque > 0.9 * held
    finally:
        if proc.poll() is None:
            proc.kill()
        dev.stop()
        net.disconnect()


def _ids_during(channel, fn, seconds=0.0):
    """The CAN ids seen on the channel while ``fn`` runs (and ``seconds`` after)."""
    import can
    spy = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
    try:
        fn()
        time.sleep(seconds)
        ids = []
        while (msg := spy.recv(timeout=0.0)) is not None:
            ids.append(msg.arbitration_id)
        return ids
    finally:
        spy.shutdown()


def test_pdos_carry_the_torque_and_the_feedback_when_the_device_offers_them(bus):
    channel, device = bus
    dev = device()
    with opened(channel) as g:
        ids = _ids_during(channel, lambda: [g.set_force(4.0 + 0.1 * k) or g.state()
                                            for k in range(20)], 0.05)
        if dev.pdo:
            assert g.counters()["pdo"] is True
            assert ids.count(0x201) == 20, "every command on RPDO1"
            assert 0x181 in ids, "feedback on TPDO1"
            assert 0x601 not in ids, "no SDO request on the command path"
            assert wait(lambda: abs(g.state().force_n - 5.9) < 0.05)
        else:
            assert g.counters()["pdo"] is False
            assert 0x201 not in ids and ids.count(0x601) >= 20 * 4   # 1 write + 3 reads each


def test_pdo_never_stays_on_sdo_and_pdo_always_needs_them(bus):
    channel, device = bus
    dev = device()
    with opened(channel, pdo="never") as g:
        ids = _ids_during(channel, lambda: g.set_force(3.0))
        assert g.counters()["pdo"] is False and 0x201 not in ids and 0x601 in ids
    strict = gripper(channel, pdo="always")
    if dev.pdo:
        strict.open()
        assert strict.counters()["pdo"] is True
        strict.close()
    else:
        from tacframe.errors import DriverError
        with pytest.raises(DriverError, match="offers no PDOs"):
            strict.open()
        strict.close()


def test_feedback_is_stale_when_the_tpdos_stop(can_sim_gripper):
    channel, dev = can_sim_gripper(pdo=True)
    with opened(channel, feedback_max_age_s=0.1) as g:
        assert g.state().fault is None
        dev._set(0x1800, 0, sub=5)                        # the device's event timer off
        assert wait(lambda: "stale feedback: TPDO1" in (g.state().fault or ""))
