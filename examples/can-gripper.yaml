# A CiA 402 gripper on a CAN bus. Try it without hardware, across processes:
#   tacframe can sim-gripper --interface udp_multicast --channel 239.74.163.2 &
#   tacframe probe examples/can-gripper.yaml --frames 5
# On a real bus: interface socketcan, channel can0 (or pcan, kvaser, slcan ...), and the node id
# and calibration file of your gripper (calibration/README.md).
world:
  driver: can_bus
  interface: udp_multicast
  channel: 239.74.163.2
gripper:
  driver: can_cia402
  node_id: 1
  calibration: calibration/can-gripper-sim.yaml
  force_range_n: [0.5, 20.0]
