"""The MuJoCo plugin: a world, a gripper, a floating arm, Tac3D-like gels and a pose source on
MuJoCo, with the configuration keys of the PyBullet plugin (tacframe.sim.params)."""
