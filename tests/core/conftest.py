import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).parent

RIG_YAML = """\
world: {driver: clock}
tactile:
  left: {driver: pattern, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}
  right: {driver: pattern, R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
gripper: {driver: ideal}
arm: {driver: ideal}
pose: {driver: ramp, rate_deg_s: 10.0}
task:
  scenario: contact
  target_deg: 20
  budget_s: 10
host:
  settle_s: 0.0
"""


def make_dist(root: Path, name: str, module_src: str | None, ep_target: str,
              version: str = "0.0.1") -> Path:
    """A minimal installed distribution: a dist-info with an entry point, and its module."""
    dist = root / f"{name}-{version}.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (dist / "entry_points.txt").write_text(f"[tacframe]\n{ep_target}\n")
    if module_src is not None:
        mod = ep_target.split("=")[1].strip()
        (root / f"{mod}.py").write_text(module_src)
    return root


@pytest.fixture
def testrig_path(tmp_path):
    """A directory holding the test rig as an installed distribution, for sys.path/PYTHONPATH."""
    root = tmp_path / "site"
    root.mkdir()
    shutil.copy(HERE / "testrig.py", root / "tacframe_testrig_mod.py")
    make_dist(root, "tacframe_testrig", None, "testrig = tacframe_testrig_mod")
    return root


@pytest.fixture
def rig_config(tmp_path):
    def write(text=RIG_YAML, name="rig.yaml"):
        p = tmp_path / name
        p.write_text(textwrap.dedent(text))
        return p
    return write


@pytest.fixture
def run_cli(testrig_path):
    """Run ``python -m tacframe ...`` in a subprocess that sees the test rig plugin."""
    def run(*args, timeout=60, **kw):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(testrig_path) + os.pathsep + env.get("PYTHONPATH", "")
        return subprocess.run([sys.executable, "-m", "tacframe", *map(str, args)],
                              capture_output=True, text=True, timeout=timeout, env=env, **kw)
    return run


@pytest.fixture
def manager(testrig_path, monkeypatch):
    """A plugin manager with the installed plugins plus the test rig, loaded from entry points."""
    monkeypatch.syspath_prepend(str(testrig_path))
    import importlib
    importlib.invalidate_caches()
    from tacframe.plugins import PluginManager
    m = PluginManager()
    m.load_entry_points()
    import tacframe_testrig_mod
    tacframe_testrig_mod.JOURNAL.clear()
    return m
