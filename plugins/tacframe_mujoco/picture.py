"""A PNG of the simulated scene (``world.picture_path``), from MuJoCo's offscreen renderer.

MuJoCo picks its OpenGL platform (``MUJOCO_GL``) when it is first imported; the world sets EGL
when there is no display, if MuJoCo was not imported before it. A program that imports MuJoCo
itself first, on a machine without a display, sets ``MUJOCO_GL=egl`` (tacframe's pytest plugin
does)."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from tacframe.extras import require


def render_png(world, path: str, width: int = 640, height: int = 480) -> str:
    """The scene seen from behind and above the hand; needs the ``plot`` extra (matplotlib)."""
    require("matplotlib", "plot").use("Agg")
    import matplotlib.pyplot as plt
    pos, _ = world.hand_pose()
    camera = mujoco.MjvCamera()
    camera.lookat[:] = pos
    camera.distance, camera.azimuth, camera.elevation = 0.45, 90.0 + 35.0, -25.0
    with mujoco.Renderer(world.model, height, width) as renderer:
        renderer.update_scene(world.data, camera)
        rgb = np.asarray(renderer.render())
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, rgb)
    return str(path)
