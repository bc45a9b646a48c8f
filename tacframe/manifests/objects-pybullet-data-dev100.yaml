# The first 100 development objects of objects-pybullet-data.yaml (random_urdfs 000-099), with
# the same draws as there (a draw depends on the seed and the object's place in the run): for
# studies that compare settings episode by episode, such as the physics' time step
# (docs/simulation.md, "A URDF object in the two engines"). Never the held-out objects.
root: pybullet_data
draw:
  length_mm: [60, 220]
  mass_kg: [0.03, 0.4]
libraries:
  random_urdfs_dev_000_099:
    range: {pattern: "random_urdfs/{:03d}/{:03d}.urdf", first: 0, last: 99}
