"""The grasp and drop checks read each pad's load (or, without forces, its contact) and the
gripper's measured force against the command."""
import numpy as np


from tacframe.geometry import matrix_from_rotvec
from tacframe.interfaces import GripperState, PoseSample, TactileFrame
from tacframe.method.grasp_monitor import DropDetector, SettleGrip, grasp_problem, pad_load
from tests.method.synth import frame

TH = (0.02, 5.0)


def loaded(load_n, sensor="s"):
    f = frame(indent_mm=0.2, sensor=sensor)
    forces = np.zeros((400, 3))
    forces[:, 2] = load_n / 400
    return TactileFrame(f.sensor_id, 0, 0.0, f.positions_mm, f.displacements_mm, f.valid,
                        forces_n=forces)


def grip(force_n):
    return GripperState(30.0, force_n, 0.0)


def test_a_pad_load_is_its_markers_normal_forces_or_its_contact():
    assert abs(pad_load(loaded(6.0), *TH).load_n - 6.0) < 1e-9
    untouched = frame(indent_mm=0.0)
    assert pad_load(untouched, *TH).load_n is None and pad_load(untouched, *TH).contact_count == 0
    assert pad_load(frame(indent_mm=0.2), *TH).contact_count == 400


def test_the_grasp_check_names_what_falls_short():
    assert grasp_problem([loaded(9.0), loaded(9.5)], grip(9.2), 10.0, 0.25, 0.7, TH) is None
    why = grasp_problem([loaded(9.0), loaded(0.0, "right")], grip(4.5), 10.0, 0.25, 0.7, TH)
    assert "tactile sensor 1 (right) carries 0.00 N of 10.00 N" in why
    # both pads touch, but the gripper measures too little: a slanted contact alone passes
    assert "the gripper measures 5.00 N" in grasp_problem([loaded(4.0), loaded(4.0)], grip(5.0),
                                                         10.0, 0.25, 0.7, TH)


def test_a_drop_is_declared_after_its_cycles_in_a_row_only():
    d = DropDetector(0.25, 3, TH)
    held, lost = [loaded(2.0), loaded(2.0)], [loaded(2.0), loaded(0.1)]
    assert [d.update(f, grip(2.0), 2.0) for f in (lost, lost, held, lost, lost)] == [None] * 5
    assert "carries 0.10 N" in d.update(lost, grip(1.0), 2.0)


def test_the_drop_check_takes_the_controllers_contact_counts_as_its_own():
    """Without forces a pad's load is its contact; counts the controller's features made of the
    same frames give the drop check the same verdicts as counting them again."""
    from tacframe.method.features import sensor_features
    touched, untouched = frame(indent_mm=0.2), frame(indent_mm=0.0, sensor="right")
    for frames in ([touched, touched], [touched, untouched]):
        counts = [sensor_features(f, *TH).contact_count for f in frames]
        mine, given = DropDetector(0.25, 1, TH), DropDetector(0.25, 1, TH)
        assert mine.update(frames, grip(2.0), 2.0) == given.update(frames, grip(2.0), 2.0, counts)
    assert "tactile sensor 1 (right) has no marker in contact" in given.update(
        [touched, untouched], grip(2.0), 2.0, [400, 0])


def test_settling_raises_the_grip_on_each_new_sample_that_turns_too_fast():
    def at(t_s, deg, reliable=True):
        return PoseSample(matrix_from_rotvec(np.radians([0.0, deg, 0.0])), t_s,
                          reliable=reliable)
    g = SettleGrip(10.0, 5.0, 1.25, 20.0)
    assert g.update(None) is False and g.seen() is None   # no sample yet: nothing seen
    assert g.update(at(0.0, 0.0)) is False              # one sample: no rate yet
    assert g.update(at(0.1, 0.4)) is False and abs(g.rate_deg_s - 4.0) < 1e-9
    assert g.update(at(0.1, 0.4)) is False              # a repeat of the last sample
    assert g.update(at(0.2, 9.0, reliable=False)) is False   # a sample the source distrusts
    assert g.update(at(0.2, 1.0)) is True and g.force_n == 12.5 and g.raised
    assert g.update(at(0.2, 1.0)) is False and g.force_n == 12.5   # nothing new: no rise
    assert abs(g.turned_deg - 1.0) < 1e-9 and abs(g.max_rate_deg_s - 6.0) < 1e-9
    for k in range(3, 8):                               # on at 10°/s: up to the maximum
        g.update(at(0.1 * k, 1.0 * (k - 1)))
    assert g.force_n == 20.0
    assert g.record() == {"force_n": 20.0, "turned_deg": 6.0, "max_rate_deg_s": 10.0}
    assert "the grip rose from 10.00 to 20.00 N" in g.message()
    assert g.seen() == "the pose source saw it turn 6.0° as it was let go, at up to 10°/s"
    still = SettleGrip(10.0, None, 1.25, 20.0)          # null: measured, never raised
    assert not any(still.update(at(0.1 * k, 5.0 * k)) for k in range(4))
    assert still.force_n == 10.0 and not still.raised and still.max_rate_deg_s > 49.0
