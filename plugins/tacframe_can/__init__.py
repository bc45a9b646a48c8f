"""A force-controlled gripper over CANopen CiA 402 (profile torque), and a simulated device."""
