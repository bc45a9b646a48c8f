# Two Tac3D sensors on one UDP port, told apart by serial number. Try it without hardware:
#   tacframe tac3d send --sn AD2-0065L --pattern shear &
#   tacframe tac3d send --sn AD2-0066R --pattern twist &
#   tacframe probe examples/tac3d-rig.yaml --frames 5
# The gripper and arm sections (the CAN gripper, a UR arm) join this file as those drivers land;
# until then this config is for `tacframe probe`.
tactile:
  left:
    driver: tac3d
    sn: AD2-0065L
    address: 127.0.0.1
    port: 9988
    # Mounting calibration (calibration/README.md): sensor +z toward the object = hand -y.
    R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
  right:
    driver: tac3d
    sn: AD2-0066R
    port: 9988
    R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
host:
  rate_hz: 30
