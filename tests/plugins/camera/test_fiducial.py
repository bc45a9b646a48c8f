"""Object orientation from ArUco markers on generated views with known poses."""
import math
import time

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="the camera plugin needs opencv: pip install 'tacframe[camera]'")

from tacframe.errors import ConfigError                                   # noqa: E402
from tacframe.geometry import rotvec_from_matrix, rpy_world               # noqa: E402
from tacframe.params import validate_params                               # noqa: E402
from tacframe.registry import DriverContext                               # noqa: E402
from tacframe.testing import Harness, PoseSourceContract                  # noqa: E402
from tacframe_camera import synth as sy                                   # noqa: E402
from tacframe_camera.calib import save_intrinsics                         # noqa: E402
from tacframe_camera.driver import FiducialPoseSource                     # noqa: E402
from tacframe_camera.fiducial import BodyTracker, MarkerPlacement, make_detector  # noqa: E402
from tacframe_camera.plugin import POSE_PARAMS                            # noqa: E402

K = np.array([[600.0, 0, 320], [0, 600, 240], [0, 0, 1]])
DICT = cv2.aruco.DICT_4X4_50
FACE = rpy_world(np.radians([0, 0, 90]))           # a body whose z faces the camera at -y


def board(first_id, size_m=0.03, gap_m=0.008):
    step = size_m + gap_m
    return [{"id": first_id + i, "size_m": size_m,
             "position_m": [(i % 2 - 0.5) * step, (0.5 - i // 2) * step, 0.0]} for i in range(4)]


def planes(markers, R_WB, t_WB):
    out = []
    for m in markers:
        tex, scale = sy.marker_texture(DICT, m["id"])
        out.append((tex, sy.marker_corners(m["size_m"], R_WB, t_WB, m.get("position_m", (0, 0, 0)),
                                           np.eye(3), scale)))
    return out


def angle_deg(A, B):
    return math.degrees(float(np.linalg.norm(rotvec_from_matrix(A.T @ B))))


@pytest.fixture()
def intrinsics(tmp_path):
    return str(save_intrinsics(tmp_path / "k.yaml", K, np.zeros(5), (640, 480), 0.1, 20))


def source(intrinsics, src, **params):
    p = validate_params(POSE_PARAMS, {"source": str(src), "intrinsics": intrinsics,
                                      "object_markers": board(0), "hand_markers": board(10),
                                      **params}, "pose")
    return FiducialPoseSource(p, DriverContext("pose"))


def scene(rng, distance_m):
    """A hand board and an object board side by side, each tilted at random, both in view."""
    R_WH = rpy_world(np.radians(rng.uniform(-30, 30, 3))) @ FACE
    R_WO = rpy_world(np.radians(rng.uniform(-30, 30, 3))) @ FACE
    t_WH, t_WO = np.array([-0.05, 0, 0.0]), np.array([0.05, 0, 0.0])
    cam = [rng.normal(0, 0.05), -distance_m, rng.normal(0, 0.05)]
    R_CW, t_CW = sy.look_at(cam, [0, 0, 0])
    return R_WH, R_WO, planes(board(10), R_WH, t_WH) + planes(board(0), R_WO, t_WO), R_CW, t_CW


def test_board_orientation_error_is_below_a_degree_median(intrinsics, tmp_path):
    rng = np.random.default_rng(7)
    src = source(intrinsics, tmp_path)
    errs, reliable = [], 0
    for k in range(40):
        R_WH, R_WO, pl, R_CW, t_CW = scene(rng, rng.uniform(0.3, 0.6))
        img = sy.render_scene(K, R_CW, t_CW, pl, noise_std=2.0, blur_sigma_px=0.6, seed=k)
        s = src.estimate(img, float(k))
        assert s is not None, f"view {k}: a board was not seen"
        errs.append(angle_deg(s.rotation, R_WH.T @ R_WO))
        reliable += s.reliable
    assert np.median(errs) <= 1.0, f"median {np.median(errs):.2f}°, max {max(errs):.2f}°"
    assert reliable >= 36


def test_a_near_frontal_single_marker_is_reported_unreliable_without_history():
    det = make_detector("DICT_4X4_50")
    single = [MarkerPlacement(7, 0.03)]
    R_CW, t_CW = sy.look_at([0, -0.5, 0], [0, 0, 0])
    for k, tilt in enumerate([2.0, 6.0, 12.0]):
        R_WB = rpy_world(np.radians([0, 0, tilt])) @ FACE
        img = sy.render_scene(K, R_CW, t_CW, planes([{"id": 7, "size_m": 0.03}], R_WB,
                                                    np.zeros(3)), noise_std=3.0, seed=k)
        corners, ids, _ = det.detectMarkers(img)
        est = BodyTracker(single).estimate(corners, ids, K, np.zeros(5))
        assert est.ambiguous and not est.reliable, f"tilt {tilt}°: a guess passed as reliable"


def test_temporal_consistency_avoids_the_flip_from_oblique_to_frontal():
    det = make_detector("DICT_4X4_50")
    bt = BodyTracker([MarkerPlacement(7, 0.03)])
    R_CW, t_CW = sy.look_at([0, -0.4, 0], [0, 0, 0])
    for k, tilt in enumerate(np.linspace(45.0, 3.0, 22)):   # a smooth turn toward face-on
        R_WB = rpy_world(np.radians([0, 0, tilt])) @ FACE
        img = sy.render_scene(K, R_CW, t_CW, planes([{"id": 7, "size_m": 0.03}], R_WB,
                                                    np.zeros(3)), noise_std=3.0, seed=k)
        corners, ids, _ = det.detectMarkers(img)
        est = bt.estimate(corners, ids, K, np.zeros(5))
        truth = R_CW @ R_WB
        _, rvecs, _, _ = cv2.solvePnPGeneric(MarkerPlacement(7, 0.03).corners_body(),
                                             corners[0].reshape(4, 2).astype(np.float64), K,
                                             np.zeros(5), flags=cv2.SOLVEPNP_IPPE_SQUARE)
        right, mirrored = sorted((cv2.Rodrigues(r)[0] for r in rvecs),
                                 key=lambda R: angle_deg(R, truth))
        assert est.reliable, f"tilt {tilt:.0f}°: history should resolve it"
        if angle_deg(right, mirrored) > 10.0:        # the two clearly apart: never the mirror
            assert angle_deg(est.R_CB, right) < 1e-6, f"tilt {tilt:.1f}°: flipped"
        assert angle_deg(est.R_CB, truth) < 8.0


def test_camera_in_hand(intrinsics, tmp_path):
    R_HCam = rpy_world(np.radians([0, 90, 0]))
    p = validate_params(POSE_PARAMS, {"source": str(tmp_path), "intrinsics": intrinsics,
                                      "object_markers": board(0),
                                      "camera_in_hand": R_HCam.tolist()}, "pose")
    src = FiducialPoseSource(p, DriverContext("pose"))
    rng = np.random.default_rng(3)
    errs = []
    for k in range(10):
        R_WO = rpy_world(np.radians(rng.uniform(-30, 30, 3))) @ FACE
        R_CW, t_CW = sy.look_at([0, -0.35, 0], [0, 0, 0])
        img = sy.render_scene(K, R_CW, t_CW, planes(board(0), R_WO, np.zeros(3)), noise_std=2.0,
                              seed=k)
        s = src.estimate(img, 0.0)
        errs.append(angle_deg(s.rotation, R_HCam @ R_CW @ R_WO))
    assert np.median(errs) < 1.0


@pytest.mark.parametrize("extra, key", [
    ({"camera_in_hand": np.eye(3).tolist()}, "pose.hand_markers"),
    ({"hand_markers": board(0)}, "pose.hand_markers"),
    ({"dictionary": "DICT_9X9_1"}, "pose.dictionary"),
    ({"object_markers": [{"id": 1}]}, "pose.object_markers[0]"),
])
def test_config_errors_name_the_key(intrinsics, tmp_path, extra, key):
    with pytest.raises(ConfigError) as err:
        source(intrinsics, tmp_path, **extra)
    assert err.value.key == key, str(err.value)


class TestFiducialContract(PoseSourceContract):
    @pytest.fixture(autouse=True)
    def _folder(self, tmp_path):
        self.folder = tmp_path

    def make(self):
        d = self.folder
        k = save_intrinsics(f"{d}/k.yaml", K, np.zeros(5), (640, 480), 0.1, 20)
        rng = np.random.default_rng(0)
        frames = []
        for i in range(6):
            _, _, pl, R_CW, t_CW = scene(rng, 0.4)
            frames.append(sy.render_scene(K, R_CW, t_CW, pl, noise_std=2.0, seed=i))
        folder = sy.write_folder(f"{d}/views", frames)
        src = source(str(k), folder, loop=True, file_rate_hz=100.0)
        return Harness(src, lambda: time.sleep(0.02))


def test_the_synthetic_camera_file_matches_the_generator():
    from tacframe_camera.calib import load_intrinsics
    K_file, dist, _ = load_intrinsics("calibration/camera-synthetic.yaml", "pose.intrinsics")
    assert np.array_equal(K_file, sy.SYNTH_K) and not dist.any()
