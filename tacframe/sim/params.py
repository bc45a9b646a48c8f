"""The parameters every simulated rig shares, whatever its engine: the scene (scenario, table,
grasp, obstacles, disturbances), the object, the gel, the gripper's drive, the arm's limits and
the pose source. An engine plugin adds its own (time step, solver) and keeps these keys, so one
config runs on either engine by changing its drivers.
"""
from __future__ import annotations

from tacframe.params import Param

_LIST = (list, type(None))


def _check_obstacles(items):
    from tacframe.sim.obstacles import check
    check(items)


def _check_object(name):
    from tacframe.sim.objects import check_object
    check_object(name)


def _check_disturbances(items):
    from tacframe.sim.disturbances import check
    check(items)


OBJECT_PARAMS = (
    Param("object", str, "glue_bottle", "a built-in object's name, or the path to a URDF file "
          "or a bare mesh (.obj, .stl)", check=_check_object),
    Param("object_scale", float, 1.0, "a URDF object: a uniform scaling of it",
          min=1e-3, max=1e3),
    Param("object_length_mm", (float, type(None)), None, "a URDF object: scale it uniformly so "
          "that its long side measures this (wins over object_scale)", "mm", min=1.0),
    Param("object_mass_kg", (float, type(None)), None, "a URDF object: its total mass, for a "
          "file whose mass is a placeholder; every link's mass and inertia scale by one factor. "
          "A bare mesh (.obj, .stl) needs it", "kg", min=1e-4),
    Param("object_inertia_from_file", bool, False, "a URDF object: use the file's inertia "
          "tensors; by default the engine computes each link's from its collision shape and mass, "
          "as many files carry a placeholder such as ixx=1"),
    Param("object_size_scale", float, 1.0, "scale a built-in object's dimensions", min=0.2, max=3.0),
    Param("object_mass_scale", float, 1.0, "scale a built-in object's mass", min=0.1, max=10.0),
    Param("object_friction_scale", float, 1.0, "scale a built-in object's friction", min=0.1,
          max=3.0),
    Param("object_stiffness_scale", float, 1.0, "scale a built-in object's contact stiffness, if "
          "its contact is compliant (the board eraser); rigid objects stay rigid", min=0.1,
          max=10.0),
    Param("object_com_shift_fraction", float, 0.0, "move a built-in object's true centre of mass "
          "along its long axis, away from the grasp (negative: toward it), by this fraction of "
          "its length; the grasp is still placed from the model's centre of mass, as a robot "
          "that estimates it from the shape would", min=-0.2, max=0.2),
)

SCENE_PARAMS = (
    Param("scenario", str, "auto", "initial layout: air, contact, or auto (the first phase's)",
          choices=("auto", "air", "contact")),
    Param("table_friction", float, 0.6, "table friction coefficient", min=0.0),
    Param("grasp_force_n", float, 10.0, "grip force while the pads close on the object", "N",
          min=0.1),
    Param("closing_speed_mm_s", float, 50.0, "how fast each pad approaches the object while the "
          "grasp closes (a Robotiq 2F-85 closes at 20-150 mm/s); the pads then push with "
          "grasp_force_n", "mm/s", min=1.0, max=500.0),
    Param("grasp_offset_fraction", float, 0.25,
          "grasp point offset from the centre of mass along the long axis, as a fraction of the "
          "length", min=0.0, max=0.45),
    Param("grasp_rolls", int, 6, "a URDF or mesh object: how many closing directions the grasp "
          "planner tries, rolled about the object's long axis 180°/N apart from its narrowest "
          "direction (1: the narrowest only). It keeps the narrowest unless the pivot axis "
          "there tilts off the closing axis and another's does not (docs/simulation.md, "
          "\"The grasp\"); the object's canonical frame, in which disturbances attach, rolls "
          "with it", min=1, max=36),
    Param("air_tilt_deg", float, 0.0, "initial tilt of the long axis, its longer +x side raised (air)",
          "deg", min=-80, max=80),
    Param("contact_tilt_deg", float, 45.0, "initial tilt of the long axis (contact), its "
          "contact_end resting on the table; a URDF or mesh object on which no section keeps "
          "the table's lever through the turn is laid out steeper, in 5° steps up to 80° "
          "(docs/simulation.md, \"The grasp\")", "deg", min=5, max=85),
    Param("contact_end", str, "long", "contact: which end rests on the table, the one far from "
          "the grasp (long: the table's push has a lever of about half the length) or the near "
          "one (short: for a thick object the contact lands almost under the grasp)",
          choices=("long", "short")),
    Param("contact_depth_m", float, 0.0005, "the gap left between the resting end and the "
          "table at the start; the first push closes it", "m", min=0.0, max=0.005),
    Param("max_opening_mm", float, 110.0, "maximum finger opening", "mm", min=20.0, max=200.0),
    Param("obstacles", _LIST, None, "fixed bodies: [{shape: box|cylinder|sphere|urdf, "
          "position_m, rpy_deg, friction, and size_m | radius_m, length_m | radius_m | path, "
          "scale}] (docs/simulation.md)", check=_check_obstacles),
    Param("disturbances", _LIST, None, "external loads on the object: [{type: constant|sine|"
          "impulse|random|cable, force_n, torque_nm, start_s, duration_s, frequency_hz, std_n}]",
          check=_check_disturbances),
    Param("charger_cable", bool, True, "the charger's cable as a spring-damper to the table"),
    Param("picture_path", (str, type(None)), None, "write a PNG of the final state on close"),
)

TACTILE_PARAMS = (
    Param("pad", str, doc="which pad: left (+y of the hand) or right", choices=("left", "right")),
    Param("rate_hz", float, 30.0, "frame rate (Tac3D: about 30 Hz)", "Hz", min=1.0, max=1000.0),
    Param("latency_s", float, 0.0, "delay from measurement to delivery", "s", min=0.0),
    Param("noise_mm", float, 0.003, "Gaussian noise on each displacement component", "mm", min=0.0),
    Param("dropout_fraction", float, 0.0, "fraction of markers reported invalid per frame",
          min=0.0, max=1.0),
    Param("rows", int, 20, "marker rows", min=2),
    Param("cols", int, 20, "marker columns", min=2),
    Param("pitch_mm", float, 1.2, "marker pitch; 20 x 1.2 mm covers the 24 mm pad", "mm", min=0.1),
    Param("normal_stiffness_n_per_mm", float, 0.1, "k_n per marker (400 markers: 40 N/mm)", "N/mm",
          min=1e-6),
    Param("shear_stiffness_n_per_mm", float, 0.1, "k_t per marker: G A / h for G = 0.15 MPa, A = 1.44 mm², h = 2 mm", "N/mm", min=1e-6),
    Param("contact_radius_mm", float, 3.0, "a0: contact radius the gel adds at 1 N", "mm", min=0.0),
    Param("coupling_length_mm", float, 1.0, "how far the elastic gel spreads a marker's load "
          "to its neighbours: σ of a Gaussian, h/2 for the 2 mm layer of k_t's derivation; 0: "
          "each marker moves under its own load alone", "mm", min=0.0),
    Param("gel_friction", float, 1.0, "μ of gel on object, as the pad's friction in the physics",
          min=0.0),
    Param("normals", bool, False, "report per-marker surface normals, as 3D_Normals of newer "
          "Tac3D SDKs: the markers under the patch take the contact's mean normal (the engine's, "
          "force-weighted over its 1-4 points), the rest +z; off by default, as older SDKs"),
)

ARM_LIMITS = (
    Param("max_speed_m_s", float, 0.1, "translation speed limit", "m/s", min=0.0),
    Param("max_angular_speed_deg_s", float, 180.0, "rotation rate limit", "deg/s", min=1.0),
)

GRIPPER_PARAMS = (
    Param("time_constant_s", float, 0.02, "first-order lag of the force drive", "s", min=0.0),
)

POSE_PARAMS = (
    Param("rate_hz", float, 30.0, "sample rate (a camera tracking fiducials)", "Hz", min=1.0),
    Param("noise_deg", float, 0.0, "orientation noise", "deg", min=0.0),
    Param("latency_s", float, 0.0, "delay", "s", min=0.0),
)
