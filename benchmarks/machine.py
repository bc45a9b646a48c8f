"""What a benchmark ran on, printed before its figures.

A figure in docs/performance.md carries its version, date and machine. The 2-vCPU VMs these
benchmarks run on differ from one machine to the next, and on one machine drift between phases
of minutes, by up to five times for a small numpy call.
So every benchmark starts with :func:`start`: it pins the process to one core and prints one
line naming tacframe's version, the date, the CPU as /proc/cpuinfo gives it, and the phase
marker the docs quote, the time of numpy's product on a 400 x 2 array (the size of a gel's
marker field, whose model is some hundred such calls a frame).

Usage, at the top of a benchmark's main(): ``machine.start()``; ``machine.release_cores()``
before a part that needs every core.
"""
from __future__ import annotations

import datetime
import os
import platform
import timeit

import numpy as np

import tacframe
from tacframe.bench_tables import cpu

PROBE_SHAPE = (400, 2)


def pin_one_core() -> None:
    """Run on core 0 only, where the OS allows it."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})


def release_cores() -> None:
    """Run on every core again (a benchmark whose later part needs them)."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, set(range(os.cpu_count() or 1)))


def numpy_probe_us(repeats: int = 5, number: int = 2000) -> float:
    """The fastest of ``repeats`` timings of numpy's elementwise product on a 400 x 2 array (µs
    a call): the phase marker docs/performance.md quotes."""
    a = np.random.default_rng(0).random(PROBE_SHAPE)
    return min(timeit.repeat(lambda: a * a, number=number, repeat=repeats)) / number * 1e6


def describe() -> str:
    """One line: tacframe's version, the UTC date, Python, numpy, the CPU and the probe."""
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    return (f"tacframe {tacframe.__version__}, {today}, Python {platform.python_version()}, "
            f"numpy {np.__version__}; {cpu()}; numpy's product on a 400 x 2 array "
            f"{numpy_probe_us():.2f} us")


def start() -> None:
    """Pin to one core and print :func:`describe`'s line."""
    pin_one_core()
    print(f"machine: {describe()}", flush=True)
