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
