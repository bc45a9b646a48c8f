"""One phase of an episode on the host (host.py has the order of an episode): the grasp
settled and checked before the first phase's method starts, the control loop with its watchdog,
drop check and early stop, and the hold check after a success.

Each function takes the :class:`~tacframe.host.Host` that runs the episode, for its rig, its
config, its clock (``now``, ``wait``), its safety limits and its events.
"""
from __future__ import annotations

import time

import numpy as np

from tacframe.errors import DeviceFault, DriverError
from tacframe.interfaces import ExplainsDrop, PlansGrasp
from tacframe.method.controller import Command, Controller, Observation
from tacframe.method.features import sensor_features, shear_ratio
from tacframe.method.grasp_monitor import DropDetector, SettleGrip, grasp_failed, grasp_problem
from tacframe.method.outcome import EarlyStop, HoldCheck, OutcomeTracker
from tacframe.records import CycleRecord
from tacframe.safety import Watchdog


def run_phase(host, index: int, phase: dict, result: dict) -> OutcomeTracker:
    """Run phase ``index`` of the task on ``host``'s rig until its outcome; ``result`` gathers
    the episode's figures and the phase's record."""
    rig = host.rig
    gripper, arm, pose_src = rig.get("gripper"), rig.get("arm"), rig.get("pose")
    sensors = [d for _, d in rig.tactile()]
    if gripper is None or arm is None or pose_src is None or not sensors:
        raise DriverError("run needs a gripper, an arm, a pose source and tactile sensors")
    R_HC = [rc.R_HC if rc.R_HC is not None else np.eye(3) for rc in host.cfg.of_kind("tactile")]
    name = phase.get("name") or f"{index}:{phase['scenario']}"
    host.event(host.now(), "phase", {"index": index, "name": name,
                                      "scenario": phase["scenario"],
                                      "target_deg": phase["target_deg"]})
    host.say(f"phase {name}: {phase['scenario']}, {phase['ablation']}, target "
             f"{phase['target_deg']}°")
    force0 = host.safety.clamp_force(phase["grip_force_n"])
    gripper.set_force(force0)
    thresholds = (phase["contact_threshold_mm"], phase["max_displacement_mm"])
    if index == 0:
        force0 = settle_grasp(host, sensors, gripper, pose_src, force0, thresholds, result)
    drops = DropDetector(host.cfg.host["drop_force_fraction"], host.cfg.host["drop_cycles"],
                         thresholds)
    force_cmd = force0
    # The planned grasp's table contact describes the first phase's start only.
    table = (host.world.table_offset_m()
             if index == 0 and isinstance(host.world, PlansGrasp) else None)
    ctrl = Controller(phase, host.period_s, R_HC, (host.safety.force_min_n,
                      host.safety.force_max_n), host.cfg.safety["max_rotation_deg_per_cycle"],
                      host.safety.max_speed_m_s, grip_force_n=force0, table_offset_m=table)
    sample = read_pose(pose_src)
    tracker = OutcomeTracker(phase, sample.rotation, host.now(), sample.slip_mm or 0.0,
                             sample.position_m)
    stale_s = host.cfg.host["watchdog_periods"] * host.period_s
    watchdog = Watchdog(len(sensors), host.now(), stale_s, host.cfg.host["hold_timeout_s"])
    early = EarlyStop(phase)
    observing = bool(host.hook.tacframe_cycle.get_hookimpls())
    perf = time.perf_counter_ns
    while True:
        if host.interrupted:
            raise KeyboardInterrupt
        if host.lockstep:
            host.world.advance(host.period_s)
        else:
            wait_frames(host, sensors, watchdog.last_index, stale_s)
        c0 = perf()
        now = host.now()
        d0 = perf()
        frames = [s.read() for s in sensors]
        grip, arm_pose = gripper.state(), arm.pose()
        d1 = perf()
        if grip.fault:
            raise DeviceFault(f"gripper fault: {grip.fault}")
        if arm_pose.fault:
            raise DeviceFault(f"arm fault: {arm_pose.fault}")
        bad = watchdog.check(now, frames)
        command = applied = None
        ctrl_ns = 0
        if bad is not None:
            if watchdog.hold(now, bad):
                arm.stop()
                host.event(now, "watchdog", {"hold": True, "reason": bad})
                host.say(f"safe hold: {bad}")
            d2 = d3 = perf()
        else:
            if watchdog.release():
                host.event(now, "watchdog", {"hold": False})
            if early.waiting:
                d2 = d3 = perf()             # an early stop: the method waits for the object
            else:
                k0 = perf()
                command = ctrl.step(Observation(now, frames, grip, arm_pose))
                k1 = perf()
                ctrl_ns = k1 - k0
                applied = host.safety.apply(command.grip_force_n, command.translate_m,
                                            command.rotate_rpy_rad, arm_pose.position_m)
                d2 = perf()
                gripper.set_force(applied.grip_force_n)
                arm.translate(applied.translate_m, applied.speed_m_s)
                if applied.rotate_rpy_rad.any():
                    arm.rotate(applied.rotate_rpy_rad)
                d3 = perf()
                if command.plan != "nominal" or ctrl.opt.last_update is not None:
                    optimiser_events(host, now, ctrl, command)
        sample = read_pose(pose_src)
        outcome = tracker.update(now, sample)
        if outcome is None and bad is None:
            # The controller's features of this cycle have counted each pad's contacts already.
            counts = (None if command is None
                      else [f.contact_count for f in command.features.per_sensor])
            lost = drops.update(frames, grip, force_cmd, counts)
            if lost:
                floor = host.cfg.host["drop_force_fraction"] * force_cmd
                held = (host.world.explain_drop(floor)
                        if isinstance(host.world, ExplainsDrop) else None)
                outcome = (tracker.sensors_lost(lost, held) if held
                           else tracker.dropped(lost))
        if applied is not None:
            force_cmd = applied.grip_force_n
        step = early.update(now, tracker) if outcome is None and bad is None else None
        if step == "stop":
            force_cmd = hold_force(host, phase)
            gripper.set_force(force_cmd)
            arm.stop()
            host.event(now, "early_stop", {"error_deg": tracker.error_deg,
                                           "approach_deg_s": tracker.approach_deg_s})
        elif step == "resume":
            host.event(now, "resume", {"error_deg": tracker.error_deg})
        if step is not None and (line := early.message(step, tracker)):
            host.say(line)
        c1 = perf()
        host.cycles += 1
        cycle_ns = c1 - c0
        drivers_ns = (d1 - d0) + (d3 - d2)
        host.timing.cycle_us.append(cycle_ns / 1e3)
        host.timing.controller_us.append(ctrl_ns / 1e3)
        host.timing.host_us.append((cycle_ns - drivers_ns - ctrl_ns) / 1e3)
        if observing:
            host.notify("tacframe_cycle", record=CycleRecord(
                host.cycles, now, index, frames, grip, arm_pose, sample, command, applied,
                command is None, tracker.error_deg, cycle_ns / 1e3))
        if outcome is not None:
            break
    hold = (hold_check(host, phase, tracker, gripper, arm, pose_src, sample)
            if tracker.outcome == "success" and tracker.holds_after else None)
    result.update({"outcome": tracker.outcome, "reason": tracker.reason,
                   "final_error_deg": tracker.error_deg,
                   "max_slip_mm": round(max(result.get("max_slip_mm", 0.0),
                                            tracker.max_slip_mm), 4),
                   "failure_modes": tracker.failure_modes,
                   "final_force_n": round(ctrl.force_n, 4),
                   "optimiser_updates": result.get("optimiser_updates", 0) + ctrl.opt.updates})
    result.setdefault("phases", []).append(
        tracker.record(name, round(host.now(), 6), sample.rotation, hold))
    host.event(host.now(), "outcome", {"phase": index, "outcome": tracker.outcome,
                                        "reason": tracker.reason})
    host.say(f"phase {name}: {tracker.outcome} ({tracker.reason}); final error "
             f"{tracker.error_deg:.2f}°, slip {tracker.max_slip_mm:.1f} mm, t={host.now():.2f} s")
    return tracker


def settle_grasp(host, sensors, gripper, pose_src, force_n: float, thresholds,
                 result: dict) -> float:
    """Let the grasp settle for ``host.settle_s``, raising the grip while the object turns
    in it (grasp_monitor.py, "Settling"), then check the grasp at the force reached. Returns
    the force the method starts from; ``result["settle"]`` says what happened."""
    h = host.cfg.host
    grip = SettleGrip(force_n, h["settle_max_rate_deg_s"], h["settle_force_gain"],
                      host.safety.force_max_n)
    grip.update(pose_src.read())
    for _ in range(int(round(h["settle_s"] / host.period_s))):
        host.wait(host.period_s)
        if grip.update(pose_src.read()):
            gripper.set_force(grip.force_n)
    result["settle"] = grip.record()
    if grip.raised:
        host.event(host.now(), "settle", result["settle"])
        host.say(grip.message())
    frames = check_grasp(host, sensors, gripper, grip.force_n, thresholds, grip.let_go_at_n,
                         grip.seen())
    # How each pad holds it as the method starts: the share of its load carried as shear.
    result["settle"]["shear_ratio"] = [
        None if r is None else round(r, 4)
        for r in (shear_ratio(sensor_features(f, *thresholds)) for f in frames)]
    return grip.force_n


def check_grasp(host, sensors, gripper, force_n: float, thresholds,
                let_go_at_n: float, seen: str | None = None) -> list:
    """Abort before the method starts unless both pads hold the object at ``force_n``; a
    grip still closing is given ``host.grasp_timeout_s`` to get there. Returns the frames
    that showed the grasp. ``seen``: what the pose source saw as the object was let go, for
    the abort's reason."""
    h = host.cfg.host
    t0 = host.now()
    while True:
        frames = [s.read() for s in sensors]
        why = ("a tactile sensor gave no frame" if any(f is None for f in frames) else
               grasp_problem(frames, gripper.state(), force_n, h["drop_force_fraction"],
                             h["grasp_min_force_fraction"], thresholds))
        if why is None:
            return frames
        if host.interrupted:
            raise KeyboardInterrupt
        if host.now() - t0 >= h["grasp_timeout_s"]:
            raise grasp_failed(why, h, host.world, force_n, let_go_at_n=let_go_at_n, seen=seen)
        host.wait(host.period_s)


def hold_check(host, phase: dict, tracker: OutcomeTracker, gripper, arm, pose_src,
               sample) -> HoldCheck:
    """After a success: the grip back to holding, the arm still, then watch the object."""
    gripper.set_force(hold_force(host, phase))
    arm.stop()
    check = HoldCheck(tracker, host.now(), sample.timestamp_s)
    while check.update(host.now(), sample) is None:
        if host.interrupted:
            raise KeyboardInterrupt
        host.wait(host.period_s)
        fault = gripper.state().fault
        if fault:
            raise DeviceFault(f"gripper fault: {fault}")
        sample = read_pose(pose_src)
    host.event(host.now(), "held", {"held": check.held, "reason": check.reason})
    return check


def hold_force(host, phase: dict) -> float:
    """The grip that holds the object still: ``hold_force_n``, or the most the safety range
    allows."""
    if phase["hold_force_n"] is None:
        return host.safety.force_max_n
    return host.safety.clamp_force(phase["hold_force_n"])


def optimiser_events(host, now: float, ctrl: Controller, command: Command) -> None:
    """The optimiser's updates and probes as events, for the observers that take them."""
    if not host.hook.tacframe_event.get_hookimpls():
        return
    up = ctrl.opt.last_update
    if up is not None:
        host.event(now, "update", {"q_before": up.q_before.tolist(),
                                   "q_after": up.q_after.tolist(),
                                   "gradient": up.gradient.tolist()})
    if command.plan == "probe" and "probe" in command.parts:
        m, s = command.parts["probe"]
        host.event(now, "probe", {"component": m, "sign": s})


def read_pose(src):
    """The pose source's sample; a source that gives none is a driver error."""
    sample = src.read()
    if sample is None:
        raise DriverError("pose source gave no sample")
    return sample


def wait_frames(host, sensors, last_index, stale_s: float) -> None:
    """Paced mode: wait until every tactile sensor has a new frame, or ``stale_s`` has passed
    (the watchdog then sees the stale one)."""
    deadline = time.monotonic() + stale_s
    while time.monotonic() < deadline:
        frames = [s.read() for s in sensors]
        if all(f is not None and f.frame_index != li for f, li in zip(frames, last_index)):
            return
        if host.interrupted:
            return
        time.sleep(0.0005)
