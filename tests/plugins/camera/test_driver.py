"""The marker-gel TactileSensor end to end: generated video or images -> capture thread ->
tracking thread -> TactileFrame in mm."""
import time

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="the camera plugin needs opencv: pip install 'tacframe[camera]'")

from tacframe.errors import ConfigError, DriverError                     # noqa: E402
from tacframe.params import validate_params                               # noqa: E402
from tacframe.registry import DriverContext                               # noqa: E402
from tacframe.testing import Harness, TactileSensorContract               # noqa: E402
from tacframe_camera import synth as sy                                   # noqa: E402
from tacframe_camera.capture import CaptureThread, Transform              # noqa: E402
from tacframe_camera.driver import MarkerGelSensor                        # noqa: E402
from tacframe_camera.plugin import GEL_PARAMS                             # noqa: E402

PITCH_MM = 1.2


def _frames(n_still, fields, **spec):
    r = sy.GelRenderer(sy.GelImageSpec(**spec))
    frames = [r.render().image for _ in range(n_still)]
    truths = [np.zeros_like(r.ref)] * n_still
    for f in fields:
        g = r.render(f)
        frames.append(g.image)
        truths.append(g.truth_px - r.ref)
    return r, frames, truths


def sensor(source, **params):
    p = validate_params(GEL_PARAMS, {"source": str(source), "rows": 20, "cols": 20,
                                     "pitch_mm": PITCH_MM, **params}, "tactile.gel")
    return MarkerGelSensor(p, DriverContext("tactile.gel"))


@pytest.fixture(scope="module")
def shear_folder(tmp_path_factory):
    # Long still and held stretches: a loaded CI machine may track only some frames (the newest
    # wins), and the reference must still come from still ones, the last frame be a held one.
    ramp = [sy.shear(0.3 * k, -0.15 * k) for k in range(1, 21)]
    r, frames, truths = _frames(25, ramp, noise_std=2.0)
    frames += [frames[-1]] * 40
    truths += [truths[-1]] * 40
    path = sy.write_folder(tmp_path_factory.mktemp("gel") / "shear", frames)
    return path, r, truths


class TestMarkerGelContract(TactileSensorContract):
    @pytest.fixture(autouse=True)
    def _folder(self, tmp_path):
        self.folder = tmp_path

    def make(self):
        r, frames, _ = _frames(12, [sy.shear(0.2 * k, 0.0) for k in range(1, 6)], noise_std=2.0)
        folder = sy.write_folder(self.folder / "gel", frames)
        s = sensor(folder, loop=True, file_rate_hz=100.0)
        return Harness(s, lambda: time.sleep(0.012))


def test_displacements_are_in_mm_from_the_printed_pitch(shear_folder):
    path, r, truths = shear_folder
    s = sensor(path, file_rate_hz=200.0)
    s.open()
    try:
        deadline = time.monotonic() + 5
        last = len(truths) - 1
        while time.monotonic() < deadline and (s.read() is None or s.read().frame_index < last):
            time.sleep(0.01)
        f = s.read()
        assert f.frame_index == last and f.marker_count == 400 and f.valid.all()
        want_mm = truths[last] * PITCH_MM / r.spec.pitch_px
        err = np.abs(f.displacements_mm[:, :2] - want_mm).max()
        assert err < 0.02, f"{err:.3f} mm off the known shear ({want_mm[0]} mm)"
        assert np.all(f.displacements_mm[:, 2] == 0.0)
        assert f.contact.all()                        # contact: all (the default)
        # positions: the printed lattice in mm, centred, plus the displacement
        assert np.allclose(f.positions_mm[0, :2] - f.displacements_mm[0, :2],
                           [-9.5 * PITCH_MM, -9.5 * PITCH_MM], atol=0.05)
    finally:
        s.close()


def test_undistorting_the_centroids_removes_lens_distortion(tmp_path):
    K = np.array([[520.0, 0, 320], [0, 520.0, 240], [0, 0, 1]])
    dist = np.array([-0.1, 0.02, 0, 0, 0])

    def distort(px):
        xy = (px - K[:2, 2]) / [K[0, 0], K[1, 1]]
        r2 = (xy ** 2).sum(axis=1, keepdims=True)
        xy = xy * (1 + dist[0] * r2 + dist[1] * r2 ** 2)
        return xy * [K[0, 0], K[1, 1]] + K[:2, 2]

    shift = np.array([4.0, 0.0])
    r0 = sy.GelRenderer(sy.GelImageSpec(margin_px=50.0))
    still = r0.render(lambda ref: distort(ref) - ref).image       # the unloaded gel, distorted
    moved = r0.render(lambda ref: distort(ref + shift) - ref).image
    folder = sy.write_folder(tmp_path / "distorted", [still] * 20 + [moved] * 60)
    cal = tmp_path / "intrinsics.yaml"
    from tacframe_camera.calib import save_intrinsics
    save_intrinsics(cal, K, dist, (640, 480), 0.0, 0)
    errs = {}
    for name, extra in (("raw", {}), ("undistorted", {"intrinsics": str(cal)})):
        s = sensor(folder, reference_frames=5, file_rate_hz=100.0, **extra)
        s.open()
        try:
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and (s.read() is None or s.read().frame_index < 79):
                time.sleep(0.01)
            d = s.read().displacements_mm[:, :2]
        finally:
            s.close()
        pitch_px = r0.spec.pitch_px
        errs[name] = np.abs(d - shift * PITCH_MM / pitch_px).max()
    assert errs["undistorted"] < 0.03, errs
    assert errs["raw"] > 3 * errs["undistorted"], errs


def test_zero_takes_a_new_reference(tmp_path):
    r, frames, truths = _frames(5, [sy.shear(0.5 * k, 0.0) for k in range(1, 9)], noise_std=2.0)
    frames += [frames[-1]] * 300                      # then held, loaded, for 3 s at 100 Hz
    folder = sy.write_folder(tmp_path / "held", frames)
    held_mm = truths[-1][0, 0] * PITCH_MM / r.spec.pitch_px
    s = sensor(folder, file_rate_hz=100.0, reference_frames=3)
    s.open()
    try:
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and (s.read() is None or s.read().frame_index < 20):
            time.sleep(0.01)
        assert abs(s.read().displacements_mm[:, 0].mean() - held_mm) < 0.02
        s.zero()                                      # the loaded gel becomes the reference
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and s.read() is None:
            time.sleep(0.01)
        assert s.counters()["references"] == 2
        assert np.abs(s.read().displacements_mm[:, :2]).max() < 0.02   # nothing moved since
    finally:
        s.close()


def test_a_slow_consumer_drops_frames_and_counts_them(shear_folder):
    path, _, _ = shear_folder
    cap = CaptureThread(str(path), Transform(), loop=True, file_rate_hz=500.0).start()
    try:
        got = []
        for _ in range(5):
            time.sleep(0.2)                           # much slower than 500 Hz, even loaded
            item = cap.latest(timeout_s=1.0, newer_than=got[-1] if got else -1)
            got.append(item[0])
        assert cap.stats["dropped"] > 0
        assert all(b > a + 1 for a, b in zip(got, got[1:])), "the newest frame did not win"
    finally:
        cap.stop()


def test_the_displaced_contact_test(shear_folder):
    path, _, _ = shear_folder
    s = sensor(path, file_rate_hz=200.0, contact="displaced", contact_displacement_mm=0.05)
    s.open()
    try:
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and (s.read() is None or s.read().frame_index < 80):
            time.sleep(0.01)
        assert s.read().contact.all()                 # 0.3 px/frame x 20: all moved
    finally:
        s.close()


@pytest.mark.parametrize("transform, expect", [
    (Transform(crop=(1, 2, 3, 2)), [[21, 22, 23], [31, 32, 33]]),
    (Transform(transpose=True), None),
    (Transform(rotate_deg=90), None),
    (Transform(flip="horizontal"), None),
])
def test_transforms(transform, expect):
    img = (np.arange(5)[:, None] * 10 + np.arange(6)[None]).astype(np.uint8)
    out = transform.apply(img)
    if expect is not None:
        assert out.tolist() == expect
    elif transform.transpose:
        assert np.array_equal(out, img.T)
    elif transform.rotate_deg == 90:
        assert np.array_equal(out, np.rot90(img))
    else:
        assert np.array_equal(out, img[:, ::-1])


def test_a_crop_outside_the_frame_is_an_error():
    with pytest.raises(ValueError, match="exceeds"):
        Transform(crop=(600, 0, 100, 10)).apply(np.zeros((480, 640), np.uint8))


def test_a_video_file_plays_through_the_driver(tmp_path):
    r, frames, truths = _frames(20, [sy.shear(0.5 * k, 0.0) for k in range(1, 11)],
                                noise_std=2.0)
    frames += [frames[-1]] * 30
    truths += [truths[-1]] * 30
    video = sy.write_video(tmp_path / "gel.avi", frames)
    s = sensor(video, file_rate_hz=200.0)
    s.open()
    try:
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and (s.read() is None or s.read().frame_index < 59):
            time.sleep(0.01)
        f = s.read()
        want = truths[59][:, 0] * PITCH_MM / r.spec.pitch_px
        # MJPG is lossy: a looser bound than on PNGs
        assert np.abs(f.displacements_mm[:, 0] - want).max() < 0.05
    finally:
        s.close()


def test_no_source_is_a_device_fault(tmp_path):
    from tacframe.errors import DeviceFault
    with pytest.raises(DeviceFault, match="no video"):
        sensor(tmp_path / "missing.avi").open()


def test_the_wrong_grid_fails_open_clearly(shear_folder):
    path, _, _ = shear_folder
    p = validate_params(GEL_PARAMS, {"source": str(path), "rows": 19, "cols": 20,
                                     "pitch_mm": 1.0}, "tactile.gel")
    s = MarkerGelSensor(p, DriverContext("tactile.gel"))
    with pytest.raises(DriverError, match="expected 19 x 20"):
        s.open()
    s.close()


def test_a_bad_intrinsics_file_names_the_key(tmp_path):
    bad = tmp_path / "k.yaml"
    bad.write_text("camera_matrix: [[1, 0], [0, 1]]\n")
    with pytest.raises(ConfigError) as err:
        sensor(tmp_path, intrinsics=str(bad))
    assert err.value.key == "tactile.gel.intrinsics"


def test_the_gel_calibration_file_gives_the_pitch_and_the_intrinsics(tmp_path):
    k = tmp_path / "k.yaml"
    from tacframe_camera.calib import save_intrinsics
    save_intrinsics(k, np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]]), np.zeros(5),
                    (640, 480), 0.1, 10)
    cal = tmp_path / "gel.yaml"
    cal.write_text(f"model: test\ndate: 2026-12-13\npitch_mm: 0.8\nintrinsics: {k}\n")
    p = validate_params(GEL_PARAMS, {"source": str(tmp_path), "rows": 20, "cols": 20,
                                     "calibration": str(cal)}, "tactile.gel")
    s = MarkerGelSensor(p, DriverContext("tactile.gel"))
    assert s.pitch_mm == 0.8 and s.K[0, 0] == 500.0


@pytest.mark.parametrize("extra, key", [
    ({}, "tactile.gel.pitch_mm"),
    ({"calibration": "calibration/gel-synthetic.yaml", "pitch_mm": 1.0}, "tactile.gel.pitch_mm"),
    ({"calibration": "nowhere.yaml"}, "tactile.gel.calibration"),
])
def test_gel_calibration_errors_name_the_key(tmp_path, extra, key):
    p = validate_params(GEL_PARAMS, {"source": str(tmp_path), "rows": 20, "cols": 20, **extra},
                        "tactile.gel")
    with pytest.raises(ConfigError) as err:
        MarkerGelSensor(p, DriverContext("tactile.gel"))
    assert err.value.key == key, str(err.value)
