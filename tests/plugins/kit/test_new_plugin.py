"""`tacframe new-plugin`: scaffold, fill in a minimal real driver, install, see it work."""
import json
import subprocess
import sys
import textwrap

FILLED = '''
"""A flat synthetic pad: every marker lightly pressed, a slow uniform shear."""
import numpy as np

from tacframe import TactileFrame


class TacframeDemo:
    def __init__(self, params, ctx):
        self.params, self.ctx, self.k = params, ctx, 0
        g = (np.arange(20) - 9.5) * 1.2
        xx, yy = np.meshgrid(g, g)
        self.ref = np.stack([xx.ravel(), yy.ravel(), np.zeros(400)], axis=1)

    def open(self):
        pass

    def close(self):
        pass

    def read(self):
        t = getattr(self.ctx.world, "time_s", None)
        self.k = int(t * 30) if t is not None else self.k + 1
        d = np.zeros((400, 3))
        d[:, 2] = -0.1
        d[:, 0] = 0.01 * self.params["example"]
        return TactileFrame(self.ctx.role, self.k, self.k / 30.0, self.ref + d, d,
                            np.ones(400, bool))

    def zero(self):
        pass
'''


def run(*args, **kw):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=120, **kw)


def test_scaffold_fill_install_and_run(tmp_path):
    root = tmp_path / "demo"
    r = run("tacframe", "new-plugin", "tacframe-demo", "--kind", "tactile", "--dir", str(root))
    assert r.returncode == 0, r.stderr
    before = run("pytest", "-q", "-p", "no:cacheprovider", "tests", cwd=root)
    assert before.returncode != 0 and "TacframeDemo.read(): return the newest" in before.stdout
    (root / "tacframe_demo" / "driver.py").write_text(FILLED)
    r = run("pip", "install", "-q", "--no-deps", "-e", str(root))
    assert r.returncode == 0, r.stderr
    try:
        plugins = json.loads(run("tacframe", "plugins", "--json").stdout)["plugins"]
        demo = next(p for p in plugins if p["name"] == "demo")
        assert demo["status"] == "ok" and demo["drivers"] == [{"kind": "tactile", "name": "demo"}]
        cfg = tmp_path / "rig.yaml"
        cfg.write_text(textwrap.dedent("""
            world: {driver: pybullet, object: glue_bottle}
            tactile:
              left: {driver: demo, R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
              right: {driver: demo, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}
            gripper: {driver: pybullet}
            arm: {driver: pybullet_floating}
            pose: {driver: pybullet}
            task: {scenario: air, target_deg: 30, budget_s: 8}
        """))
        r = run("tacframe", "run", str(cfg), "--json")
        assert r.returncode in (0, 1), r.stderr
        assert json.loads(r.stdout)["cycles"] > 30
        after = run("pytest", "-q", "-p", "no:cacheprovider", "tests", cwd=root)
        assert after.returncode == 0, after.stdout
    finally:
        run("pip", "uninstall", "-q", "-y", "tacframe-demo")
