"""benchmarks/machine.py: the line every benchmark prints before its figures."""
import importlib.util
import os
import re
from pathlib import Path

import pytest

import tacframe

MACHINE = Path(__file__).resolve().parents[2] / "benchmarks" / "machine.py"


def load():
    spec = importlib.util.spec_from_file_location("bench_machine", MACHINE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_line_names_the_version_the_date_the_cpu_and_the_probe():
    line = load().describe()
    assert line.startswith(f"tacframe {tacframe.__version__}, ")
    assert re.search(r", \d{4}-\d{2}-\d{2}, Python 3\.", line)
    assert f"{os.cpu_count()} cores" in line
    probe = re.search(r"numpy's product on a 400 x 2 array (\d+\.\d+) us$", line)
    assert probe and 0.0 < float(probe.group(1)) < 1000.0


def test_the_pin_holds_one_core_and_the_release_gives_every_core_back():
    machine = load()
    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("this OS has no CPU affinity (os.sched_getaffinity)")
    before = os.sched_getaffinity(0)
    try:
        machine.pin_one_core()
        assert os.sched_getaffinity(0) == {0}
        machine.release_cores()
        assert os.sched_getaffinity(0) == set(range(os.cpu_count()))
    finally:
        os.sched_setaffinity(0, before)
