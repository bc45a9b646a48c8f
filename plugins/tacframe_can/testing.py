"""pytest fixtures of the CAN plugin (entry point ``pytest11: tacframe_can``)."""
import itertools

import pytest

_n = itertools.count()


@pytest.fixture
def can_sim_gripper():
    """can_sim_gripper(**device_options) -> (channel, device): a simulated CiA 402 gripper on a
    fresh python-can virtual channel; point a can_cia402 driver at interface virtual and that
    channel. Stopped after the test."""
    import canopen
    from tacframe_can.device import SimGripperDevice
    made = []

    def make(node_id: int = 1, **kw):
        channel = f"tacframe-fixture-{next(_n)}"
        net = canopen.Network()
        net.connect(interface="virtual", channel=channel, receive_own_messages=False)
        dev = SimGripperDevice(net, node_id, **kw).start()
        made.append((net, dev))
        return channel, dev
    yield make
    for net, dev in made:
        dev.stop()
        net.disconnect()
