# Public objects that come with PyBullet's own data folder (the pybullet package ships them; no
# download): `tacframe bench objects --manifest objects-pybullet-data`, from any folder (tacframe
# ships this file; examples/bench/objects-pybullet-data.yaml links to it).
#
# Each object is scaled and weighted, per episode, into the everyday range a two-finger gripper
# with a 110 mm opening is for: its long side drawn uniformly from 60-220 mm (the object scaled
# uniformly, world.object_length_mm) and its total mass from 30-400 g (world.object_mass_kg;
# these files carry placeholder masses, 0.1 kg for every random_urdfs object, 1 kg for the mug).
# The draw depends on the seed and the object only: the same object in both scenarios.
root: pybullet_data
draw:
  length_mm: [60, 220]
  mass_kg: [0.03, 0.4]
libraries:
  named:
    objects:
      - jenga/jenga.urdf
      - domino/domino.urdf
      - lego/lego.urdf
      - objects/mug.urdf
      - duck_vhacd.urdf
      - teddy_vhacd.urdf
  # PyBullet's 1000 random convex-decomposed blobs. The method is developed on 000-499 and
  # reported on 500-999, which no parameter is ever tuned on; run it with
  # --library random_urdfs_heldout. One file is broken: 168.obj's vertices are all "nan", so
  # neither engine can build it, and the bench counts it as not loaded.
  random_urdfs_dev:
    range: {pattern: "random_urdfs/{:03d}/{:03d}.urdf", first: 0, last: 499}
  random_urdfs_heldout:
    range: {pattern: "random_urdfs/{:03d}/{:03d}.urdf", first: 500, last: 999}
    held_out: true
