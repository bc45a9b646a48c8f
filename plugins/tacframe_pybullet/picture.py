"""A PNG of the simulated scene (``world.picture_path``), from PyBullet's software renderer."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb

from tacframe.extras import require


def render_png(world, path: str, width: int = 640, height: int = 480) -> str:
    """The scene seen from behind and above the hand; needs the ``plot`` extra (matplotlib)."""
    require("matplotlib", "plot").use("Agg")
    import matplotlib.pyplot as plt
    pos, _ = world.hand_pose()
    view = pb.computeViewMatrixFromYawPitchRoll(pos.tolist(), 0.45, 35, -25, 0, 2,
                                                physicsClientId=world.client)
    proj = pb.computeProjectionMatrixFOV(50, width / height, 0.01, 5.0,
                                         physicsClientId=world.client)
    img = pb.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER,
                            physicsClientId=world.client)
    rgb = np.reshape(np.array(img[2], dtype=np.uint8), (height, width, 4))[:, :, :3]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, rgb)
    return str(path)
