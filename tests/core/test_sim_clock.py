"""The simulated world's clock (tacframe.sim.base.SimWorld.advance): step hooks before every
physics step, samplers after a step once one of them is due, each sampling at its own times."""
from types import SimpleNamespace

from tacframe.sim.base import SAMPLE_SLACK_S, SimWorld


class Clock(SimWorld):
    """A world with no engine: its physics step only counts."""

    def __init__(self, dt_s: float):
        super().__init__({"time_step_s": dt_s, "scenario": "air"},
                         SimpleNamespace(seed=0, config={}))
        self.physics_steps = 0

    def _physics_step(self) -> None:
        self.physics_steps += 1


class Sampler:
    """Samples every ``period_s`` from ``start_s``, as the simulated sensors do; logs every call."""

    def __init__(self, world: SimWorld, period_s: float, start_s: float = 0.0):
        self.world, self.period_s, self.next_t = world, period_s, start_s
        self.calls, self.samples = [], []

    def __call__(self, t: float) -> float:
        self.calls.append(self.world.steps)
        if t + SAMPLE_SLACK_S >= self.next_t:
            self.samples.append(self.world.steps)
            self.next_t += self.period_s
        return self.next_t


def polled(dt_s: float, period_s: float, start_s: float, steps: range) -> list[int]:
    """The steps at which a sampler polled after every step would sample."""
    out, next_t = [], start_s
    for k in steps:
        if k * dt_s + SAMPLE_SLACK_S >= next_t:
            out.append(k)
            next_t += period_s
    return out


def test_samplers_sample_at_their_own_times_and_are_called_only_when_one_is_due():
    w = Clock(1 / 960)
    hooks = []
    w.add_step_hook(lambda dt: hooks.append(w.steps))
    fast, slow = Sampler(w, 1 / 30), Sampler(w, 1 / 9, start_s=0.05)
    w.add_sampler(fast)
    w.add_sampler(slow)
    w.advance(1.0)
    assert w.physics_steps == 960 and hooks == list(range(960))   # a hook before every step
    assert fast.samples == polled(w.dt, 1 / 30, 0.0, range(1, 961))
    assert slow.samples == polled(w.dt, 1 / 9, 0.05, range(1, 961))
    assert len(fast.samples) == 31 and len(slow.samples) == 9   # t = 0 to 1 s, both ends
    # Called together, and only at the steps where one of them samples (after the first step,
    # where a new sampler is always asked).
    due = sorted(set(fast.samples) | set(slow.samples) | {1})
    assert fast.calls == slow.calls == due


def test_a_sampler_added_while_the_world_runs_is_asked_at_the_next_step():
    w = Clock(0.001)
    first = Sampler(w, 0.1)
    w.add_sampler(first)
    w.advance(0.05)
    added_s = w.time_s
    late = Sampler(w, 0.01, start_s=added_s)
    w.add_sampler(late)
    w.advance(0.001)
    assert late.samples == [w.steps]
    w.advance(0.1)
    assert late.samples == polled(0.001, 0.01, added_s, range(late.samples[0], w.steps + 1))
    assert first.samples == polled(0.001, 0.1, 0.0, range(1, w.steps + 1))
    calls = len(first.calls) + len(late.calls)
    w.remove_sampler(first)
    w.remove_sampler(late)
    w.advance(0.1)                                       # nothing left to ask
    assert w.steps == 251 and len(first.calls) + len(late.calls) == calls


def test_a_reading_is_kept_for_its_step_and_read_afresh_after_the_next():
    w = Clock(0.001)
    reads = []

    def read():
        reads.append(w.steps)
        return ("contacts at step", w.steps)

    assert w.step_cached("pad", read) == w.step_cached("pad", read)
    assert reads == [0, 0]                        # before the first step: always afresh
    w.advance(0.001)
    assert w.step_cached("pad", read) == w.step_cached("pad", read) == ("contacts at step", 1)
    assert w.step_cached("other pad", read) == ("contacts at step", 1)
    assert reads == [0, 0, 1, 1]                  # once per key and step
    w.advance(0.001)
    assert w.step_cached("pad", read) == ("contacts at step", 2)
    w.forget_readings()                           # a new scene at the same step
    w.step_cached("pad", read)
    assert reads == [0, 0, 1, 1, 2, 2]
