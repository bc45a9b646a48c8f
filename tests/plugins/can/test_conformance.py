"""The CAN CiA 402 gripper passes the Gripper suite against the simulated device."""
import time

import canopen

from tacframe.params import validate_params
from tacframe.registry import DriverContext
from tacframe.testing import GripperContract, Harness
from tacframe_can.device import SimGripperDevice
from tacframe_can.driver import CanGripper
from tacframe_can.plugin import GRIPPER_PARAMS
from tests.plugins.can.test_can_gripper import _channels


class TestCanGripper(GripperContract):
    settle_advances = 150       # the fingers need ~0.75 s to travel onto the object; load slows it

    def make(self):
        channel = f"conf-{next(_channels)}"
        net = canopen.Network()
        net.connect(interface="virtual", channel=channel, receive_own_messages=False)
        dev = SimGripperDevice(net, 1).start()
        g = CanGripper(validate_params(GRIPPER_PARAMS, {"channel": channel}, "gripper"),
                       DriverContext(role="gripper"))

        def cleanup():
            dev.stop()
            net.disconnect()
        return Harness(g, lambda: time.sleep(0.02), cleanup,
                       held_force_n=lambda: 0.02 * dev.torque,
                       fault=lambda: dev.inject("overcurrent"), max_force_n=20.0)
