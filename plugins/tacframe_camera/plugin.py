"""Entry point of the camera plugin (group ``tacframe``, name ``camera``). Needs ``[camera]``."""
from __future__ import annotations

import tacframe
from tacframe import DriverSpec, Param

TACFRAME_PLUGIN_API = 1
# What the plugin needs beyond the core, and the extra that installs it.
TACFRAME_REQUIRES = {"cv2": "tacframe[camera]"}

SOURCE_PARAMS = (
    Param("source", (str, int), doc="a device index, a video file, a stream URL or a folder of "
          "images"),
    Param("loop", bool, False, "rewind a video file or folder at its end (tests, demos)"),
    Param("file_rate_hz", float, 30.0, "the pace at which a file or folder is played", "Hz",
          min=0.1),
    Param("crop", (list, type(None)), None, "[x, y, w, h] of the raw frame", "px", shape=(4,)),
    Param("transpose", bool, False, "transpose the frame (DIGIT's come transposed)"),
    Param("rotate_deg", int, 0, "rotate counter-clockwise after the crop", "deg",
          choices=(0, 90, 180, 270)),
    Param("flip", str, "none", "flip after the rotation",
          choices=("none", "horizontal", "vertical", "both")),
    Param("single_thread_opencv", bool, True, "cv2.setNumThreads(1): leave the other cores to "
          "the control loop"),
    Param("open_timeout_s", float, 5.0, "how long open() and zero() wait for frames", "s",
          min=0.1),
)

GEL_PARAMS = SOURCE_PARAMS + (
    Param("rows", int, doc="marker rows of the printed grid", min=2),
    Param("cols", int, doc="marker columns of the printed grid", min=2),
    Param("calibration", (str, type(None)), None, "the gel's calibration file (calibration/"
          "README.md): pitch_mm and, optionally, intrinsics; or give those two keys here"),
    Param("pitch_mm", (float, type(None)), None, "the printed marker pitch (the px-to-mm "
          "scale), when there is no calibration file", unit="mm", min=0.01),
    Param("intrinsics", (str, type(None)), None, "camera intrinsics file (tacframe calibrate "
          "camera); centroids are undistorted when given"),
    Param("dark_markers", bool, True, "dark dots on a bright gel (false: bright on dark)"),
    Param("reference_frames", int, 10, "no-contact frames whose median is the reference",
          min=1),
    Param("threshold_offset", float, 8.0, "least darkness below the local mean that makes a dot",
          "grey levels", min=1.0),
    Param("gate_fraction", float, 0.5, "assignment gate as a fraction of the pitch", min=0.05,
          max=0.9),
    Param("contact", str, "all", "which markers the method counts, a 2D gel having no "
          "indentation: all valid markers (an object that covers the gel), or those displaced "
          "by more than contact_displacement_mm", choices=("all", "displaced")),
    Param("contact_displacement_mm", float, 0.05, "the 'displaced' contact test's threshold",
          "mm", min=0.0),
)


_MARKERS = "[{id, size_m, position_m, rpy_deg}]: each marker's place in the body (m, deg)"
POSE_PARAMS = SOURCE_PARAMS + (
    Param("intrinsics", str, doc="camera intrinsics file (tacframe calibrate camera)"),
    Param("dictionary", str, "DICT_4X4_50", "the ArUco dictionary the markers come from"),
    Param("object_markers", list, doc="markers on the object, " + _MARKERS),
    Param("hand_markers", (list, type(None)), None, "markers on the gripper, " + _MARKERS +
          "; with a camera fixed in the world"),
    Param("camera_in_hand", (list, type(None)), None, "R_HCam, for a camera fixed to the "
          "gripper instead of hand_markers", shape=(3, 3)),
    Param("ambiguity_ratio", float, 0.6, "a planar pose is ambiguous when its reprojection "
          "error exceeds this fraction of the other solution's", min=0.0, max=1.0),
    Param("near_frontal_deg", float, 25.0, "a single marker seen closer to face-on than this "
          "is ambiguous", "deg", min=0.0, max=90.0),
)


def _pose(params, ctx):
    from tacframe_camera.driver import FiducialPoseSource
    return FiducialPoseSource(params, ctx)


def _gel(params, ctx):
    from tacframe_camera.driver import MarkerGelSensor
    return MarkerGelSensor(params, ctx)


@tacframe.hookimpl
def tacframe_drivers():
    return [DriverSpec("tactile", "camera_markers", _gel, GEL_PARAMS,
                       "a camera on a marker gel (GelSight Mini, DIGIT, GelSlim, DIY): 2D "
                       "displacements in mm, z = 0"),
            DriverSpec("pose", "camera_fiducials", _pose, POSE_PARAMS,
                       "the object's orientation relative to the hand from ArUco markers")]


def _configure_camera(p):
    sub = p.add_subparsers(dest="camera", metavar="ACTION", required=True)
    s = sub.add_parser("synth", help="write a generated marker-gel video (or image folder) with "
                       "a known displacement, and its ground truth")
    s.add_argument("out", help="a .avi/.mkv video, or a folder for PNGs")
    s.add_argument("--scene", choices=("gel", "fiducials"), default="gel",
                   help="a marker gel, or hand and object fiducial boards (the object turning "
                        "by --amplitude-px degrees; camera: calibration/camera-synthetic.yaml)")
    s.add_argument("--pattern", choices=("shear", "twist", "bulge", "still"), default="shear",
                   help="the markers' motion: a uniform shear, a twist about the contact, a "
                        "bulge outward, or none (default shear)")
    s.add_argument("--frames", type=int, default=60, help="frames after the still ones "
                   "(default 60)")
    s.add_argument("--still-frames", type=int, default=15,
                   help="no-contact frames first (the driver's reference)")
    s.add_argument("--rows", type=int, default=20, help="marker rows (default 20)")
    s.add_argument("--cols", type=int, default=20, help="marker columns (default 20)")
    s.add_argument("--amplitude-px", type=float, default=6.0, help="the pattern's largest "
                   "displacement (shear, bulge) or angle in degrees (twist)")
    s.add_argument("--noise", type=float, default=2.0, help="sensor noise, grey levels")
    s.add_argument("--seed", type=int, default=0, help="the noise's seed (default 0)")


def _run_camera(args) -> int:
    from tacframe_camera.cli import synth
    return synth(args)


def _configure_calibrate(p):
    sub = p.add_subparsers(dest="target", metavar="TARGET", required=True)
    c = sub.add_parser("camera", help="camera intrinsics from ChArUco board views")
    c.add_argument("views", nargs="?", help="a folder of images or a video of the board")
    c.add_argument("--squares", default="7x5", help="chessboard squares, COLUMNSxROWS")
    c.add_argument("--square-mm", type=float, default=30.0, help="a square's printed side")
    c.add_argument("--marker-mm", type=float, default=22.0, help="a marker's printed side")
    c.add_argument("--dictionary", default="DICT_5X5_100",
                   help="the board's ArUco dictionary, as OpenCV names it (default DICT_5X5_100)")
    c.add_argument("--out", default="calibration/camera-intrinsics.yaml",
                   help="the intrinsics file to write (default calibration/camera-intrinsics.yaml)")
    c.add_argument("--write-board", metavar="PNG", help="write the board to print, and stop")


def _run_calibrate(args) -> int:
    from tacframe_camera.calibrate import run
    return run(args)


@tacframe.hookimpl
def tacframe_commands():
    from tacframe.registry import CommandSpec
    return [CommandSpec("camera", "camera tools: `tacframe camera synth`", _configure_camera,
                        _run_camera),
            CommandSpec("calibrate", "calibrations: `tacframe calibrate camera VIEWS`",
                        _configure_calibrate, _run_calibrate)]
