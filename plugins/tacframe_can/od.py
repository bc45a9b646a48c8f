"""The object dictionary both sides use (shared/specs/CIA402-GRIPPER.md, "Objects")."""
from __future__ import annotations

import canopen.objectdictionary as od
from canopen.objectdictionary import ODArray, ODVariable, ObjectDictionary

# CiA 402 states: (mask, value) on the statusword.
STATES = {
    "switch-on disabled": (0x4F, 0x40),
    "ready to switch on": (0x6F, 0x21),
    "switched on": (0x6F, 0x23),
    "operation enabled": (0x6F, 0x27),
    "quick stop active": (0x6F, 0x07),
    "fault": (0x4F, 0x08),
}
STATUS = {name: value for name, (mask, value) in STATES.items()}
SHUTDOWN, SWITCH_ON, ENABLE, QUICK_STOP, FAULT_RESET = 0x06, 0x07, 0x0F, 0x02, 0x80
PROFILE_TORQUE = 4

ERROR_CODES = {0x0000: "no error", 0x2310: "overcurrent", 0x8130: "heartbeat (host) lost",
               0x5441: "enable refused"}


def state_of(statusword: int) -> str:
    for name, (mask, value) in STATES.items():
        if statusword & mask == value:
            return name
    return f"unknown (statusword 0x{statusword:04X})"


def _var(d, name, index, sub, dtype, default, access="rw"):
    v = ODVariable(name, index, sub)
    v.data_type, v.default, v.access_type = dtype, default, access
    d.add_object(v) if sub == 0 else None
    return v


def gripper_dictionary(max_torque_permille: int = 1000, rated_torque_mnm: int = 500,
                       with_max_torque: bool = True) -> ObjectDictionary:
    d = ObjectDictionary()
    _var(d, "controlword", 0x6040, 0, od.UNSIGNED16, 0)
    _var(d, "statusword", 0x6041, 0, od.UNSIGNED16, 0x40, "ro")
    _var(d, "modes of operation", 0x6060, 0, od.INTEGER8, 0)
    _var(d, "modes of operation display", 0x6061, 0, od.INTEGER8, 0, "ro")
    _var(d, "supported drive modes", 0x6502, 0, od.UNSIGNED32, 1 << 3, "ro")
    _var(d, "target torque", 0x6071, 0, od.INTEGER16, 0)
    if with_max_torque:
        _var(d, "max torque", 0x6072, 0, od.UNSIGNED16, max_torque_permille)
    _var(d, "motor rated torque", 0x6076, 0, od.UNSIGNED32, rated_torque_mnm, "ro")
    _var(d, "torque actual value", 0x6077, 0, od.INTEGER16, 0, "ro")
    _var(d, "position actual value", 0x6064, 0, od.INTEGER32, 0, "ro")
    _var(d, "error code", 0x603F, 0, od.UNSIGNED16, 0, "ro")
    _var(d, "producer heartbeat time", 0x1017, 0, od.UNSIGNED16, 0)
    for index, name, n, dtype in ((0x1016, "consumer heartbeat time", 1, od.UNSIGNED32),
                                  (0x1029, "error behaviour", 1, od.UNSIGNED8)):
        arr = ODArray(name, index)
        arr.add_member(_var(d, "count", index, 0, od.UNSIGNED8, n, "ro"))
        for sub in range(1, n + 1):
            arr.add_member(_var(d, f"{name} {sub}", index, sub, dtype, 0))
        d.add_object(arr)
    return d
