"""The tac3d driver passes the TactileSensor suite, fed by the sender over loopback."""
import time

from tacframe.registry import DriverContext
from tacframe.testing import Harness, TactileSensorContract
from tacframe_tac3d.driver import Tac3DSensor
from tacframe_tac3d.sender import Sender, pattern
from tests.plugins.tac3d.test_driver import free_port


class TestTac3D(TactileSensorContract):
    def make(self):
        port = free_port()
        s = Tac3DSensor({"address": "127.0.0.1", "port": port, "sn": "C-1",
                         "max_pending_frames": 64, "max_frame_age_s": 1.0},
                        DriverContext(role="tactile.left"))
        tx = Sender(("127.0.0.1", port), "C-1")
        t = [0.0]

        def advance():
            t[0] += 1 / 30
            tx.send_frame(pattern("twist", t[0], tx.ref), t[0])
            time.sleep(0.003)
        return Harness(s, advance, tx.close, idle=lambda: time.sleep(0.02))
