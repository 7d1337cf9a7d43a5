"""Offscreen pictures of the arena from above (the paper's figure 1) and videos, with EGL.

``MUJOCO_GL`` must be set before ``mujoco`` is first imported; the ``khepera`` command sets it to
``egl``, which works without a display (through Mesa on machines without a GPU).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

TOP_VIEW_FOVY = 30.0  # degrees: a narrow lens far away, nearly an orthographic plan view


class ArenaCamera:
    """Renders a world from straight above, framing the whole arena."""

    def __init__(self, world, size: int = 800):
        size = min(size, world.model.vis.global_.offwidth, world.model.vis.global_.offheight)
        self.world = world
        self.renderer = mujoco.Renderer(world.model, size, size)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = [0.0, 0.0, 0.0]
        self.camera.elevation = -90.0
        self.camera.azimuth = 90.0
        half = world.half_side + 0.03
        self.camera.distance = half / math.tan(math.radians(TOP_VIEW_FOVY / 2)) + 0.05
        world.model.vis.global_.fovy = TOP_VIEW_FOVY

    def render(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """An RGB image of the world now, or with the positions ``qpos`` (from a record) put in."""
        data = self.world.data
        if qpos is not None:
            data = mujoco.MjData(self.world.model)
            data.qpos[:] = qpos
            mujoco.mj_kinematics(self.world.model, data)
        self.renderer.update_scene(data, self.camera)
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def save_png(path: Path, image: np.ndarray) -> None:
    import imageio.v3 as iio

    iio.imwrite(path, image)


def save_video(path: Path, frames, fps: int = 30) -> None:
    """Write RGB frames to an MP4 (H.264 through imageio's ffmpeg)."""
    import imageio.v2 as imageio

    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=16) as writer:
        for frame in frames:
            writer.append_data(frame)
