"""The controller host: runs the method on a rig, phase by phase, with the safety limits.

Two modes (``host.mode``):

- **lockstep**: the world is a :class:`~tacframe.interfaces.SteppedWorld`; each cycle advances its
  clock by one period, so an episode runs as fast as the machine allows and is deterministic for
  a seed.
- **paced**: real hardware; each cycle waits for a new frame from every tactile sensor.

Each phase runs in phase.py. Before the method starts, the grasp check (grasp_monitor.py) verifies that both pads hold the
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

from tacframe import __version__
from tacframe.config import Config
from tacframe.errors import DriverError, ObjectRefused, TacframeError, exit_code_for
from tacframe.interfaces import ReportsGrasp, SteppedWorld
from tacframe.phase import run_phase
from tacframe.records import Timing
from tacframe.rig import Rig
from tacframe.safety import SafetyLimits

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
        self.notify("tacframe_event", event=ev)

    def notify(self, name: str, **kw) -> None:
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

    def now(self) -> float:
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
            self.notify("tacframe_episode_start", info=self._info())
            phases = self.cfg.task["phases"]
            for i, phase in enumerate(phases):
                tracker = run_phase(self, i, phase, result)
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
        self.notify("tacframe_episode_end", result=result)
        for obs in self.observers:
            if self.manager.pm.is_registered(obs):
                self.manager.pm.unregister(obs)
        return result

    def _safe_now(self) -> float:
        try:
            return self.now()
        except Exception:
            return 0.0

    def _info(self) -> dict:
        return {"config": self.cfg.raw, "source": self.cfg.source, "seed": self.seed,
                "tacframe_version": __version__,
                "plugins": {i.name: i.version for i in self.manager.infos},
                "period_s": self.period_s, "lockstep": self.lockstep}

    def wait(self, seconds: float) -> None:
        if self.lockstep:
            self.world.advance(seconds)
        else:
            time.sleep(seconds)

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

