"""The controller host: runs the method on a rig, phase by phase, with the safety limits.

Two modes (``host.mode``):

- **lockstep**: the world is a :class:`~tacframe.interfaces.SteppedWorld`; each cycle advances its
  clock by one period, so an episode runs as fast as the machine allows and is deterministic for
  a seed.
- **paced**: real hardware; each cycle waits for a new frame from every tactile sensor.

Before the method starts, the grasp check (grasp_monitor.py) verifies that both pads hold the
object at the commanded force, else the episode aborts, "grasp failed"; in every cycle the drop
check ends the phase as slipped, dropped, once the pads have lost the object, or, where the world
knows its pads still hold it (``ExplainsDrop``, a simulation), as stopped: the tactile sensors
lost the contact, not the pads the object. The early stop
(``task.stop_lead_s``) stops the method one lead before the pose source predicts the object in
the success window: the grip goes to the hold force, the arm stops and the controller waits; an
object that comes to rest outside the window lets it go on. After a success the method goes on
toward the target (``task.stop_within_deg``), and then the hold check (outcome.py) decides
whether it is held.

The watchdog turns a stale sensor (no new frame for ``host.watchdog_periods`` periods) or an invalid
one (no valid marker) into a safe hold: the arm stops and the grip is kept. A hold that lasts
``host.hold_timeout_s`` aborts the episode. A device fault aborts at once. On any end, an
exception, SIGINT or SIGTERM: the arm stops, the grip is **kept**, the drivers close in reverse
order and the observers are flushed.
"""
from __future__ import annotations

import signal
import sys
import time
from typing import Any

import numpy as np

from tacframe import __version__
from tacframe.config import Config
from tacframe.errors import (DeviceFault, DriverError, ObjectRefused, TacframeError,
                             exit_code_for)
from tacframe.interfaces import ExplainsDrop, PlansGrasp, ReportsGrasp, SteppedWorld
from tacframe.method.controller import Command, Controller, Observation
from tacframe.method.features import sensor_features, shear_ratio
from tacframe.method.grasp_monitor import (DropDetector, SettleGrip, grasp_failed,
                                           grasp_problem)
from tacframe.method.outcome import EarlyStop, HoldCheck, OutcomeTracker
from tacframe.records import CycleRecord, Timing
from tacframe.rig import Rig
from tacframe.safety import SafetyLimits, Watchdog


class Host:
    def __init__(self, cfg: Config, manager: Any, *, seed: int = 0, observers: list = (),
                 log=sys.stderr, quiet: bool = False, handle_signals: bool = True):
        self.cfg, self.manager, self.seed = cfg, manager, seed
        self.rig = Rig(cfg, manager.registry, seed)
        self.log, self.quiet = log, quiet
        self.period_s = 1.0 / cfg.host["rate_hz"]
        self.safety = SafetyLimits(cfg.safety, self.period_s)
        self.observers = list(observers)
        self.hook = manager.pm.hook
        self.interrupted = False
        self.handle_signals = handle_signals
        self.timing = Timing()
        self.events: list[dict] = []
        self.cycles = 0
        self._t0_s = 0.0
        self.counters: dict = {}

    # -- helpers ---------------------------------------------------------------------------
    def say(self, msg: str) -> None:
        if not self.quiet:
            print(f"tacframe: {msg}", file=self.log)

    def event(self, t_s: float, kind: str, detail: Any) -> None:
        ev = {"t_s": t_s, "kind": kind, "detail": detail}
        self.events.append(ev)
        self._notify("tacframe_event", event=ev)

    def _notify(self, name: str, **kw) -> None:
        """Call each implementation on its own: one that raises is unregistered for the rest of
        the run and reported, and the others still get the call (an observer must never take
        the rig down)."""
        for impl in getattr(self.hook, name).get_hookimpls():
            try:
                impl.function(**kw)
            except Exception as exc:
                self.manager.pm.unregister(impl.plugin)
                self.say(f"observer {impl.plugin_name} failed in {name} and was removed: {exc}")
                if name != "tacframe_event":
                    self.event(self._safe_now(), "observer_error",
                               {"observer": impl.plugin_name, "hook": name, "error": str(exc)})

    def _now(self) -> float:
        return self.world.time_s if self.lockstep else time.monotonic() - self._t0_s

    # -- the episode -------------------------------------------------------------------------
    def run(self) -> dict:
        wall0 = time.perf_counter()
        result: dict = {"outcome": "aborted", "reason": "", "final_error_deg": None,
                        "max_slip_mm": 0.0, "failure_modes": []}
        for obs in self.observers:
            self.manager.pm.register(obs)
        old_handlers = self._install_signals()
        tracker = None
        try:
            self.rig.build()
            self.world = self.rig.world
            mode = self.cfg.host["mode"]
            self.lockstep = mode == "lockstep" or (mode == "auto" and isinstance(self.world, SteppedWorld))
            if self.lockstep and not isinstance(self.world, SteppedWorld):
                raise DriverError("host.mode is lockstep, but the world driver has no simulated "
                                  "clock (advance, time_s)")
            self.rig.open()
            self._t0_s = time.monotonic()
            self._notify("tacframe_episode_start", info=self._info())
            phases = self.cfg.task["phases"]
            for i, phase in enumerate(phases):
                tracker = self._run_phase(i, phase, result)
                if tracker.outcome != "success":
                    break
                if not tracker.holds_after and i + 1 < len(phases):
                    # The phase succeeded, but going on from there lost the object: the task
                    # cannot go on to the next phase.
                    result.update(outcome="slipped", failure_modes=["SL"],
                                  reason=f"after phase {i}'s success: {tracker.went_on['reason']}")
                    break
        except KeyboardInterrupt:
            result["outcome"], result["reason"] = "interrupted", "interrupted by signal"
        except ObjectRefused as exc:
            # Outside what the rig can do, said with the physics before the episode: not a fault.
            result["outcome"], result["reason"] = "refused", str(exc)
            result["exit_code"] = exit_code_for(exc)
            self.event(self._safe_now(), "refused", exc.detail)
        except TacframeError as exc:
            result["outcome"], result["reason"] = "aborted", str(exc)
            # a config error found while building or opening the drivers is still a config
            # error (2); a fault is an abort (3)
            result["exit_code"] = exit_code_for(exc)
            self.event(self._safe_now(), "fault", str(exc))
        except Exception as exc:  # a bug in a driver or the controller: stop safely, then report
            result["outcome"], result["reason"] = "aborted", f"{type(exc).__name__}: {exc}"
            self.event(self._safe_now(), "fault", result["reason"])
        finally:
            self._shutdown()
            self._restore_signals(old_handlers)
        if self.interrupted and result["outcome"] not in ("aborted",):
            result["outcome"], result["reason"] = "interrupted", "interrupted by signal"
        phases = result.get("phases") or []
        result["held"] = bool(result["outcome"] == "success" and phases
                              and all(ph.get("held") for ph in phases))
        scen = [p["scenario"] for p in self.cfg.task["phases"]]
        abl = [p["ablation"] for p in self.cfg.task["phases"]]
        result.update({"cycles": self.cycles, "duration_s": round(self._safe_now(), 6),
                       "wall_s": round(time.perf_counter() - wall0, 4),
                       "scenario": "+".join(scen), "ablation": "+".join(dict.fromkeys(abl)),
                       "seed": self.seed, "timing": self.timing.summary()})
        if self.counters:
            result["counters"] = self.counters
        world = getattr(self, "world", None)            # None when the rig did not build
        if isinstance(world, ReportsGrasp) and (grasp := world.grasp_report()) is not None:
            result["grasp"] = grasp
        self._notify("tacframe_episode_end", result=result)
        for obs in self.observers:
            if self.manager.pm.is_registered(obs):
                self.manager.pm.unregister(obs)
        return result

    def _safe_now(self) -> float:
        try:
            return self._now()
        except Exception:
            return 0.0

    def _info(self) -> dict:
        return {"config": self.cfg.raw, "source": self.cfg.source, "seed": self.seed,
                "tacframe_version": __version__,
                "plugins": {i.name: i.version for i in self.manager.infos},
                "period_s": self.period_s, "lockstep": self.lockstep}

    def _wait(self, seconds: float) -> None:
        if self.lockstep:
            self.world.advance(seconds)
        else:
            time.sleep(seconds)

    def _run_phase(self, index: int, phase: dict, result: dict) -> OutcomeTracker:
        rig = self.rig
        gripper, arm, pose_src = rig.get("gripper"), rig.get("arm"), rig.get("pose")
        sensors = [d for _, d in rig.tactile()]
        if gripper is None or arm is None or pose_src is None or not sensors:
            raise DriverError("run needs a gripper, an arm, a pose source and tactile sensors")
        R_HC = [rc.R_HC if rc.R_HC is not None else np.eye(3) for rc in self.cfg.of_kind("tactile")]
        name = phase.get("name") or f"{index}:{phase['scenario']}"
        self.event(self._now(), "phase", {"index": index, "name": name,
                                          "scenario": phase["scenario"],
                                          "target_deg": phase["target_deg"]})
        self.say(f"phase {name}: {phase['scenario']}, {phase['ablation']}, target "
                 f"{phase['target_deg']}°")
        force0 = self.safety.clamp_force(phase["grip_force_n"])
        gripper.set_force(force0)
        thresholds = (phase["contact_threshold_mm"], phase["max_displacement_mm"])
        if index == 0:
            force0 = self._settle(sensors, gripper, pose_src, force0, thresholds, result)
        drops = DropDetector(self.cfg.host["drop_force_fraction"], self.cfg.host["drop_cycles"],
                             thresholds)
        force_cmd = force0
        # The planned grasp's table contact describes the first phase's start only.
        table = (self.world.table_offset_m()
                 if index == 0 and isinstance(self.world, PlansGrasp) else None)
        ctrl = Controller(phase, self.period_s, R_HC, (self.safety.force_min_n,
                          self.safety.force_max_n), self.cfg.safety["max_rotation_deg_per_cycle"],
                          self.safety.max_speed_m_s, grip_force_n=force0, table_offset_m=table)
        sample = self._pose(pose_src)
        tracker = OutcomeTracker(phase, sample.rotation, self._now(), sample.slip_mm or 0.0,
                                 sample.position_m)
        stale_s = self.cfg.host["watchdog_periods"] * self.period_s
        watchdog = Watchdog(len(sensors), self._now(), stale_s, self.cfg.host["hold_timeout_s"])
        early = EarlyStop(phase)
        observing = bool(self.hook.tacframe_cycle.get_hookimpls())
        perf = time.perf_counter_ns
        while True:
            if self.interrupted:
                raise KeyboardInterrupt
            if self.lockstep:
                self.world.advance(self.period_s)
            else:
                self._wait_frames(sensors, watchdog.last_index, stale_s)
            c0 = perf()
            now = self._now()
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
                    self.event(now, "watchdog", {"hold": True, "reason": bad})
                    self.say(f"safe hold: {bad}")
                d2 = d3 = perf()
            else:
                if watchdog.release():
                    self.event(now, "watchdog", {"hold": False})
                if early.waiting:
                    d2 = d3 = perf()             # an early stop: the method waits for the object
                else:
                    k0 = perf()
                    command = ctrl.step(Observation(now, frames, grip, arm_pose))
                    k1 = perf()
                    ctrl_ns = k1 - k0
                    applied = self.safety.apply(command.grip_force_n, command.translate_m,
                                                command.rotate_rpy_rad, arm_pose.position_m)
                    d2 = perf()
                    gripper.set_force(applied.grip_force_n)
                    arm.translate(applied.translate_m, applied.speed_m_s)
                    if applied.rotate_rpy_rad.any():
                        arm.rotate(applied.rotate_rpy_rad)
                    d3 = perf()
                    if command.plan != "nominal" or ctrl.opt.last_update is not None:
                        self._optimiser_events(now, ctrl, command)
            sample = self._pose(pose_src)
            outcome = tracker.update(now, sample)
            if outcome is None and bad is None:
                lost = drops.update(frames, grip, force_cmd)
                if lost:
                    floor = self.cfg.host["drop_force_fraction"] * force_cmd
                    held = (self.world.explain_drop(floor)
                            if isinstance(self.world, ExplainsDrop) else None)
                    outcome = (tracker.sensors_lost(lost, held) if held
                               else tracker.dropped(lost))
            if applied is not None:
                force_cmd = applied.grip_force_n
            step = early.update(now, tracker) if outcome is None and bad is None else None
            if step == "stop":
                force_cmd = self._hold_force(phase)
                gripper.set_force(force_cmd)
                arm.stop()
                self.event(now, "early_stop", {"error_deg": tracker.error_deg,
                                               "approach_deg_s": tracker.approach_deg_s})
            elif step == "resume":
                self.event(now, "resume", {"error_deg": tracker.error_deg})
            if step is not None and (line := early.message(step, tracker)):
                self.say(line)
            c1 = perf()
            self.cycles += 1
            cycle_ns = c1 - c0
            drivers_ns = (d1 - d0) + (d3 - d2)
            self.timing.cycle_us.append(cycle_ns / 1e3)
            self.timing.controller_us.append(ctrl_ns / 1e3)
            self.timing.host_us.append((cycle_ns - drivers_ns - ctrl_ns) / 1e3)
            if observing:
                self._notify("tacframe_cycle", record=CycleRecord(
                    self.cycles, now, index, frames, grip, arm_pose, sample, command, applied,
                    command is None, tracker.error_deg, cycle_ns / 1e3))
            if outcome is not None:
                break
        hold = (self._hold_check(phase, tracker, gripper, arm, pose_src, sample)
                if tracker.outcome == "success" and tracker.holds_after else None)
        result.update({"outcome": tracker.outcome, "reason": tracker.reason,
                       "final_error_deg": tracker.error_deg,
                       "max_slip_mm": round(max(result.get("max_slip_mm", 0.0),
                                                tracker.max_slip_mm), 4),
                       "failure_modes": tracker.failure_modes,
                       "final_force_n": round(ctrl.force_n, 4),
                       "optimiser_updates": result.get("optimiser_updates", 0) + ctrl.opt.updates})
        result.setdefault("phases", []).append(
            tracker.record(name, round(self._now(), 6), sample.rotation, hold))
        self.event(self._now(), "outcome", {"phase": index, "outcome": tracker.outcome,
                                            "reason": tracker.reason})
        self.say(f"phase {name}: {tracker.outcome} ({tracker.reason}); final error "
                 f"{tracker.error_deg:.2f}°, slip {tracker.max_slip_mm:.1f} mm, t={self._now():.2f} s")
        return tracker

    def _settle(self, sensors, gripper, pose_src, force_n: float, thresholds,
                result: dict) -> float:
        """Let the grasp settle for ``host.settle_s``, raising the grip while the object turns
        in it (grasp_monitor.py, "Settling"), then check the grasp at the force reached. Returns
        the force the method starts from; ``result["settle"]`` says what happened."""
        h = self.cfg.host
        grip = SettleGrip(force_n, h["settle_max_rate_deg_s"], h["settle_force_gain"],
                          self.safety.force_max_n)
        grip.update(pose_src.read())
        for _ in range(int(round(h["settle_s"] / self.period_s))):
            self._wait(self.period_s)
            if grip.update(pose_src.read()):
                gripper.set_force(grip.force_n)
        result["settle"] = grip.record()
        if grip.raised:
            self.event(self._now(), "settle", result["settle"])
            self.say(grip.message())
        frames = self._check_grasp(sensors, gripper, grip.force_n, thresholds, grip.let_go_at_n)
        # How each pad holds it as the method starts: the share of its load carried as shear.
        result["settle"]["shear_ratio"] = [
            None if r is None else round(r, 4)
            for r in (shear_ratio(sensor_features(f, *thresholds)) for f in frames)]
        return grip.force_n

    def _check_grasp(self, sensors, gripper, force_n: float, thresholds,
                     let_go_at_n: float) -> list:
        """Abort before the method starts unless both pads hold the object at ``force_n``; a
        grip still closing is given ``host.grasp_timeout_s`` to get there. Returns the frames
        that showed the grasp."""
        h = self.cfg.host
        t0 = self._now()
        while True:
            frames = [s.read() for s in sensors]
            why = ("a tactile sensor gave no frame" if any(f is None for f in frames) else
                   grasp_problem(frames, gripper.state(), force_n, h["drop_force_fraction"],
                                 h["grasp_min_force_fraction"], thresholds))
            if why is None:
                return frames
            if self.interrupted:
                raise KeyboardInterrupt
            if self._now() - t0 >= h["grasp_timeout_s"]:
                raise grasp_failed(why, h, self.world, force_n, let_go_at_n=let_go_at_n)
            self._wait(self.period_s)

    def _hold_check(self, phase: dict, tracker: OutcomeTracker, gripper, arm, pose_src,
                    sample) -> HoldCheck:
        """After a success: the grip back to holding, the arm still, then watch the object."""
        gripper.set_force(self._hold_force(phase))
        arm.stop()
        check = HoldCheck(tracker, self._now(), sample.timestamp_s)
        while check.update(self._now(), sample) is None:
            if self.interrupted:
                raise KeyboardInterrupt
            self._wait(self.period_s)
            fault = gripper.state().fault
            if fault:
                raise DeviceFault(f"gripper fault: {fault}")
            sample = self._pose(pose_src)
        self.event(self._now(), "held", {"held": check.held, "reason": check.reason})
        return check

    def _hold_force(self, phase: dict) -> float:
        """The grip that holds the object still: ``hold_force_n``, or the most the safety range
        allows."""
        if phase["hold_force_n"] is None:
            return self.safety.force_max_n
        return self.safety.clamp_force(phase["hold_force_n"])

    def _optimiser_events(self, now: float, ctrl: Controller, command: Command) -> None:
        if not self.hook.tacframe_event.get_hookimpls():
            return
        up = ctrl.opt.last_update
        if up is not None:
            self.event(now, "update", {"q_before": up.q_before.tolist(),
                                       "q_after": up.q_after.tolist(),
                                       "gradient": up.gradient.tolist()})
        if command.plan == "probe" and "probe" in command.parts:
            m, s = command.parts["probe"]
            self.event(now, "probe", {"component": m, "sign": s})

    def _pose(self, src):
        sample = src.read()
        if sample is None:
            raise DriverError("pose source gave no sample")
        return sample

    def _wait_frames(self, sensors, last_index, stale_s: float) -> None:
        deadline = time.monotonic() + stale_s
        while time.monotonic() < deadline:
            frames = [s.read() for s in sensors]
            if all(f is not None and f.frame_index != li for f, li in zip(frames, last_index)):
                return
            if self.interrupted:
                return
            time.sleep(0.0005)

    def _shutdown(self) -> None:
        """Stop the arm, keep the grip, close in reverse order, flush observers."""
        self.counters = {}
        for role, driver in self.rig.drivers.items():   # e.g. a receiver's datagram counts
            fn = getattr(driver, "counters", None)
            if callable(fn) and role in self.rig.opened:
                try:
                    self.counters[role] = fn()
                except Exception as exc:
                    self.counters[role] = {"error": str(exc)}
        arm = self.rig.drivers.get("arm")
        if arm is not None and "arm" in self.rig.opened:
            try:
                arm.stop()
            except Exception as exc:
                self.say(f"arm stop failed: {exc}")
        # The gripper is deliberately left holding: closing a gripper driver keeps the grip.
        self.rig.close(self.log)

    # -- signals -----------------------------------------------------------------------------
    def _install_signals(self):
        import threading
        if not self.handle_signals or threading.current_thread() is not threading.main_thread():
            return None

        def handler(signum, frame):
            self.interrupted = True
        return {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}

    def _restore_signals(self, old) -> None:
        if old:
            for sig, h in old.items():
                signal.signal(sig, h)

