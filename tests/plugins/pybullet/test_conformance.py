"""The built-in PyBullet drivers pass their kinds' conformance suites (tacframe.testing)."""
import math

from tacframe.plugins import default_manager
from tacframe.testing import (ArmContract, GripperContract, Harness, PoseSourceContract,
                              TactileSensorContract)
from tacframe_pybullet.drivers import pad_normal_force

from ..rigs import open_rig


def _rig(*roles_to_open, arm="pybullet_floating"):
    """A rig from the example with the world (and the named roles) open; the rest unopened."""
    return open_rig(default_manager(), "examples/sim-air.yaml",
                    ["world.object=board_eraser", f"arm.driver={arm}"], roles_to_open)


class TestPyBulletTactile(TactileSensorContract):
    def make(self):
        r = _rig("gripper")
        return Harness(r.drivers["tactile.left"], lambda: r.world.advance(1 / 30), r.world.close)


class TestPyBulletGripper(GripperContract):
    def make(self):
        r = _rig()
        w = r.world
        g = r.drivers["gripper"]
        return Harness(g, lambda: w.advance(1 / 30), w.close, fault=g.inject_fault,
                       held_force_n=lambda: 0.5 * (pad_normal_force(w, 0) + pad_normal_force(w, 1)))


class TestPyBulletFloatingArm(ArmContract):
    def make(self):
        r = _rig("gripper")
        arm = r.drivers["arm"]
        return Harness(arm, lambda: r.world.advance(1 / 30), r.world.close,
                       extras={"period_s": 1 / 30, "max_speed_m_s": arm.max_speed_m_s,
                               "max_angular_speed_deg_s": math.degrees(arm.max_ang_rad_s)})


class TestPyBulletPose(PoseSourceContract):
    def make(self):
        r = _rig("gripper")
        return Harness(r.drivers["pose"], lambda: r.world.advance(1 / 30), r.world.close)


class TestPyBulletPandaArm(ArmContract):
    def make(self):
        r = _rig("gripper", arm="pybullet_panda")
        arm = r.drivers["arm"]
        return Harness(arm, lambda: r.world.advance(1 / 30), r.world.close,
                       extras={"period_s": 1 / 30, "max_speed_m_s": arm.max_speed_m_s,
                               "max_angular_speed_deg_s": math.degrees(arm.max_ang_rad_s)})
