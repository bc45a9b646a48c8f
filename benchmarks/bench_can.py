"""CAN gripper timing on python-can's virtual bus, against the simulated CiA 402 device.

Usage: python benchmarks/bench_can.py [--seconds 10]
- command-to-feedback latency: a torque command (SDO download, confirmed by the device) followed
  by one feedback read (SDO upload of 0x6071), p50/p99;
- a sustained 500 Hz command stream: achieved rate and how late the last command ran (a growing
  backlog would show as growing lateness).
"""
import argparse
import time

import canopen
import numpy as np

from tacframe.params import validate_params
from tacframe.registry import DriverContext
from tacframe_can.device import SimGripperDevice
from tacframe_can.driver import CanGripper
from tacframe_can.plugin import GRIPPER_PARAMS


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    net = canopen.Network()
    net.connect(interface="virtual", channel="bench", receive_own_messages=False)
    dev = SimGripperDevice(net, 1).start()
    g = CanGripper(validate_params(GRIPPER_PARAMS, {"channel": "bench"}, "gripper"),
                   DriverContext(role="gripper"))
    g.open()
    lat = []
    for k in range(2000):
        f = 2.0 + (k % 50) * 0.1
        t0 = time.perf_counter()
        g.set_force(f)
        back = g._sdo(0x6071)
        lat.append((time.perf_counter() - t0) * 1e3)
        assert back == g.encode(f)
    lat = np.array(lat)
    print(f"command-to-feedback (SDO write + read back), virtual bus: p50 {np.percentile(lat, 50):.3f} ms, "
          f"p99 {np.percentile(lat, 99):.3f} ms")
    period = 1 / 500
    n = int(args.seconds * 500)
    t0 = time.perf_counter()
    late = []
    for k in range(n):
        g.set_force(2.0 + (k % 100) * 0.05)
        target = t0 + (k + 1) * period
        late.append(time.perf_counter() - (t0 + k * period))
        slack = target - time.perf_counter()
        if slack > 0:
            time.sleep(slack)
    wall = time.perf_counter() - t0
    late = np.array(late) * 1e3
    print(f"500 Hz command stream for {args.seconds:.0f} s: {n / wall:.1f} commands/s achieved; "
          f"lateness p50 {np.percentile(late, 50):.3f} ms, p99 {np.percentile(late, 99):.3f} ms, "
          f"last 100 mean {late[-100:].mean():.3f} ms (first 100: {late[:100].mean():.3f} ms)")
    g.close()
    dev.stop()
    net.disconnect()


if __name__ == "__main__":
    main()
