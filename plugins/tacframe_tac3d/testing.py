"""pytest fixtures of the Tac3D plugin (entry point ``pytest11: tacframe_tac3d``)."""
import socket

import pytest


@pytest.fixture
def tac3d_sender():
    """tac3d_sender(sn="AD2-0065L") -> (Sender, port): a loopback sender and a free port to bind
    a tac3d driver to (address 127.0.0.1). Closed after the test."""
    from tacframe_tac3d.sender import Sender
    made = []

    def make(sn: str = "AD2-0065L"):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
        probe.close()
        s = Sender(("127.0.0.1", port), sn)
        made.append(s)
        return s, port
    yield make
    for s in made:
        s.close()
