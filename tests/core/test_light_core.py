"""The core installs light: a fresh virtual environment with `pip install <this tree>` and no
extra pulls none of pybullet, matplotlib or ray and lists the simulation plugin as not installed,
with what to install, rather than broken. The real rig (examples/ur-rig.yaml: Tac3D, CAN
gripper, UR arm, a camera on fiducials) says it needs the camera's extra; with that one added,
it checks."""
import json
import shutil
import subprocess
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_the_core_alone_runs_a_real_rig_config_and_names_the_missing_extras(tmp_path):
    # Installed from a copy, so that the build leaves nothing in the tree.
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", ".venv", "out", "build", "*.egg-info", "__pycache__", ".pytest_cache"))
    env_dir = tmp_path / "core"
    venv.create(env_dir, with_pip=True)
    py, tacframe = env_dir / "bin" / "python", env_dir / "bin" / "tacframe"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", str(src)], capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    listed = subprocess.run([str(py), "-m", "pip", "list", "--format=json"], capture_output=True,
                            text=True, timeout=120)
    names = {p["name"].lower() for p in json.loads(listed.stdout)}
    assert "tacframe" in names and not names & {"pybullet", "matplotlib", "ray", "tqdm",
                                                   "foxglove-sdk"}

    plugins = subprocess.run([str(tacframe), "plugins", "--json"], capture_output=True,
                             text=True, timeout=120, cwd=ROOT)
    assert plugins.returncode == 0, plugins.stderr
    by_name = {p["name"]: p for p in json.loads(plugins.stdout)["plugins"]}
    sim = by_name["pybullet"]
    assert sim["status"] == "not installed" and "tacframe[sim]" in sim["error"]
    assert ("world", "pybullet") in {(d["kind"], d["name"]) for d in sim["drivers"]}
    assert by_name["tac3d"]["status"] == "ok" and by_name["can"]["status"] == "ok"
    assert not [p for p in by_name.values() if p["status"] == "broken"]

    def check(config):
        return subprocess.run([str(tacframe), "check", config], capture_output=True, text=True,
                              timeout=120, cwd=ROOT)
    rig = check("examples/ur-rig.yaml")
    assert rig.returncode == 2 and "pose.driver" in rig.stderr, rig.stderr
    assert "pip install 'tacframe[camera]'" in rig.stderr
    sim = check("examples/sim-air.yaml")
    assert sim.returncode == 2 and "pip install 'tacframe[sim]'" in sim.stderr, sim.stderr

    r = subprocess.run([str(py), "-m", "pip", "install", "-q", f"{src}[camera]"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    rig = check("examples/ur-rig.yaml")
    assert rig.returncode == 0, rig.stdout + rig.stderr
    listed = subprocess.run([str(py), "-m", "pip", "list", "--format=json"], capture_output=True,
                            text=True, timeout=120)
    names = {p["name"].lower() for p in json.loads(listed.stdout)}
    assert not names & {"pybullet", "matplotlib", "ray"}
