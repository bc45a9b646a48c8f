"""The pytest plugin's fixtures, used as a plugin author would."""
import pytest


def test_run_config_runs_a_whole_episode(run_config):
    result = run_config("examples/sim-air.yaml", "world.object=glue_bottle")
    assert result["outcome"] == "success" and result["cycles"] > 10


@pytest.mark.tacframe_object("stapler")
@pytest.mark.tacframe_scenario("contact")
def test_sim_rig_builds_the_chosen_object_and_scenario(sim_rig):
    w = sim_rig.world
    assert w.obj.spec.name == "stapler" and w.scenario == "contact"
    w.advance(0.1)
    assert sim_rig.get("gripper").state().force_n > 1.0


@pytest.mark.tacframe_object("mouse")
@pytest.mark.tacframe_engine("mujoco")
def test_sim_rig_builds_on_the_chosen_engine(sim_rig):
    pytest.importorskip("mujoco", reason="needs the mujoco extra")
    w = sim_rig.world
    assert type(w).__name__ == "MuJoCoWorld" and w.spec.name == "mouse"
    w.advance(0.1)
    assert sim_rig.get("gripper").state().force_n > 1.0


def test_sim_clock_is_a_stepped_world(sim_clock):
    from tacframe.interfaces import SteppedWorld
    assert isinstance(sim_clock, SteppedWorld) and sim_clock.time_s == 0.0
    sim_clock.advance(0.5)
    assert sim_clock.time_s == 0.5
    with pytest.raises(ValueError):
        sim_clock.advance(-1)


def test_the_tac3d_sender_fixture_feeds_a_driver(tac3d_sender):
    import time
    import numpy as np
    from tacframe.registry import DriverContext
    from tacframe_tac3d.driver import Tac3DSensor
    sender, port = tac3d_sender("FX-1")
    s = Tac3DSensor({"address": "127.0.0.1", "port": port, "sn": "FX-1", "max_pending_frames": 8,
                     "max_frame_age_s": 1.0}, DriverContext(role="tactile.left"))
    s.open()
    try:
        sender.send_frame(np.zeros((400, 3)), 0.0)
        deadline = time.time() + 5
        while s.read() is None and time.time() < deadline:
            time.sleep(0.005)
        assert s.read() is not None
    finally:
        s.close()


def test_the_can_sim_gripper_fixture_answers_a_driver(can_sim_gripper):
    from tacframe.params import validate_params
    from tacframe.registry import DriverContext
    from tacframe_can.driver import CanGripper
    from tacframe_can.plugin import GRIPPER_PARAMS
    channel, dev = can_sim_gripper()
    g = CanGripper(validate_params(GRIPPER_PARAMS, {"channel": channel}, "gripper"),
                   DriverContext(role="gripper"))
    g.open()
    try:
        assert dev.state == "operation enabled"
    finally:
        g.close()
