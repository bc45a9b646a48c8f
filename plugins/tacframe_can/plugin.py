"""Entry point of the CAN plugin (group ``tacframe``, name ``can``)."""
from __future__ import annotations

import sys
import time

import tacframe
from tacframe import DriverSpec, Param
from tacframe.registry import CommandSpec

TACFRAME_PLUGIN_API = 1
_OPT_INT = (int, type(None))

BUS_PARAMS = (
    Param("interface", str, "virtual", "any python-can interface: socketcan, pcan, kvaser, slcan, "
          "virtual, udp_multicast"),
    Param("channel", str, "tacframe", "the interface's channel (can0, PCAN_USBBUS1, a group...)"),
    Param("bitrate", _OPT_INT, None, "bit rate, where the interface takes one", "bit/s"),
)

GRIPPER_PARAMS = BUS_PARAMS + (
    Param("node_id", int, 1, "the gripper's CANopen node id", min=1, max=127),
    Param("host_node_id", int, 100, "the id under which the host sends its heartbeat", min=1,
          max=127),
    Param("calibration", str, "calibration/can-gripper-sim.yaml", "force-to-torque calibration"),
    Param("force_range_n", list, [0.5, 20.0], "the gripper's safe force range", "N", shape=(2,)),
    Param("heartbeat_ms", int, 50, "the device's heartbeat period", "ms", min=1),
    Param("host_heartbeat_ms", int, 50, "our heartbeat period", "ms", min=1),
    Param("host_loss_timeout_ms", int, 300, "the device declares the host lost after this long "
          "without its heartbeat (0x1016)", "ms", min=1, max=65535),
    Param("sdo_timeout_s", float, 0.3, "SDO response timeout", "s", min=0.001),
    Param("state_timeout_s", float, 0.5, "how long a 402 state change may take", "s", min=0.001),
    Param("feedback_max_age_s", float, 0.2, "feedback older than this is stale", "s", min=0.0),
    Param("pdo", str, "auto", "auto: use RPDO1/TPDO1 when the device maps them, else SDO; "
          "never: SDO only; always: fail without them", choices=("auto", "never", "always")),
    Param("release_torque_permille", float, 200.0, "opening torque of release()", min=0.0),
)


def _bus(params, ctx):
    from tacframe_can.driver import CanBus
    return CanBus(params, ctx)


def _gripper(params, ctx):
    from tacframe_can.driver import CanGripper
    return CanGripper(params, ctx)


@tacframe.hookimpl
def tacframe_drivers():
    return [DriverSpec("world", "can_bus", _bus, BUS_PARAMS, "a CAN bus shared by its devices"),
            DriverSpec("gripper", "can_cia402", _gripper, GRIPPER_PARAMS,
                       "a force-controlled gripper, CANopen CiA 402 profile torque")]


def _configure(p):
    sub = p.add_subparsers(dest="can", metavar="ACTION", required=True)
    s = sub.add_parser("sim-gripper", help="run a simulated CiA 402 gripper node")
    s.add_argument("--interface", default="udp_multicast",
                   help="the python-can interface (default udp_multicast; socketcan for a real bus)")
    s.add_argument("--channel", default="239.74.163.2",
                   help="the interface's channel (default 239.74.163.2; can0 for socketcan)")
    s.add_argument("--node-id", type=int, default=1, help="the CANopen node id (default 1)")
    s.add_argument("--object-width-mm", type=float, default=40.0,
                   help="the width of the object between the jaws, where they stop (default 40)")
    s.add_argument("--seconds", type=float, default=3600.0,
                   help="how long the node runs before it stops (default 3600; Ctrl-C stops it)")


def _run(args) -> int:
    import canopen
    from tacframe_can.device import SimGripperDevice
    net = canopen.Network()
    net.connect(interface=args.interface, channel=args.channel)
    dev = SimGripperDevice(net, args.node_id, object_width_mm=args.object_width_mm).start()
    print(f"sim-gripper: node {args.node_id} on {args.interface}:{args.channel}", file=sys.stderr)
    try:
        time.sleep(args.seconds)
    except KeyboardInterrupt:
        pass
    finally:
        dev.stop()
        net.disconnect()
    return 0


@tacframe.hookimpl
def tacframe_commands():
    return [CommandSpec("can", "CAN tools: `tacframe can sim-gripper`", _configure, _run)]
