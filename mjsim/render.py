"""Offscreen pictures of the arena with EGL: the plan view and the photo view, from the world or from
recorded poses, and videos.

The views are the cameras the world builder puts into the scene (``mjsim.world``): ``top_view`` straight
down over the arena (north up, shadows off: what the vision module measures) and ``photo_view``, an oblique
view with soft shadows, as a photographer beside the arena would take it (the paper's figure 1). They are
named cameras of the compiled model, so ``python -m mujoco.viewer`` shows them too.

``MUJOCO_GL`` must be set before ``mujoco`` is first imported; ``mjsim`` sets it to ``egl``, which works
without a display (through Mesa on machines without a GPU).
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

#: view name -> (camera in the scene, default image size as (width, height))
VIEWS = {"top": ("top_view", (960, 960)), "photo": ("photo_view", (1280, 960))}


def unavailable() -> str | None:
    """Why offscreen rendering cannot work here, in one sentence, where that can be told without trying
    (trying an OpenGL that needs a display, where there is none, can end the process); None otherwise."""
    backend = os.environ.get("MUJOCO_GL", "").lower()
    if backend in ("glx", "glfw") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return (f"MUJOCO_GL={backend} needs a display and there is none (DISPLAY is not set); unset MUJOCO_GL "
                f"or set it to egl to render offscreen")
    return None


@dataclass(frozen=True)
class PinholeCamera:
    """A camera's projection: ``rotation`` has the camera's axes in the world as columns (it looks along
    its -z, x to the image's right, y up); images are ``width`` x ``height`` pixels, row 0 at the top."""

    position: np.ndarray
    rotation: np.ndarray
    fovy_deg: float
    width: int
    height: int

    @property
    def focal(self) -> float:
        """Focal length in pixels."""
        return self.height / 2 / math.tan(math.radians(self.fovy_deg) / 2)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (n, 2) as (column, row) of world points (n, 3)."""
        local = (np.asarray(points, float) - self.position) @ self.rotation
        depth = -local[:, 2]
        return np.column_stack([self.width / 2 + self.focal * local[:, 0] / depth,
                                self.height / 2 - self.focal * local[:, 1] / depth])

    def to_plane(self, pixels: np.ndarray, z: float | np.ndarray = 0.0) -> np.ndarray:
        """The world points (n, 3) on the horizontal plane(s) at height ``z`` that pixels (n, 2) show."""
        pixels = np.asarray(pixels, float).reshape(-1, 2)
        rays = np.column_stack([(pixels[:, 0] - self.width / 2) / self.focal,
                                -(pixels[:, 1] - self.height / 2) / self.focal, -np.ones(len(pixels))])
        directions = rays @ self.rotation.T
        along = (np.asarray(z, float) - self.position[2]) / directions[:, 2]
        return self.position + along[:, None] * directions

    @classmethod
    def of(cls, model: mujoco.MjModel, data: mujoco.MjData, camera: int, width: int, height: int) -> "PinholeCamera":
        return cls(position=data.cam_xpos[camera].copy(), rotation=data.cam_xmat[camera].reshape(3, 3).copy(),
                   fovy_deg=float(model.cam_fovy[camera]), width=width, height=height)


class ArenaView:
    """Renders a world through one of its views (``VIEWS``).

    Args:
      world: the built world.
      view: "top" or "photo".
      size: (width, height) in pixels; by default the view's, within the model's offscreen buffer.
    """

    def __init__(self, world, view: str = "top", size: tuple[int, int] | None = None):
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r}; choose one of {', '.join(VIEWS)}")
        name, default = VIEWS[view]
        model = world.model
        width, height = size or default
        scale = min(1.0, model.vis.global_.offwidth / width, model.vis.global_.offheight / height)
        self.width, self.height = int(width * scale), int(height * scale)
        self.world, self.view = world, view
        self.camera_id = model.camera(name).id
        self.renderer = mujoco.Renderer(model, self.height, self.width)
        self.option = mujoco.MjvOption()
        self.option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = False  # the barrier's ray is no part of a picture
        self._data = mujoco.MjData(model)

    def pose(self, qpos: np.ndarray | None = None) -> mujoco.MjData:
        """The world's data now, or a data with the positions ``qpos`` (from a record) put in."""
        if qpos is None:
            return self.world.data
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(self.world.model, self._data)
        mujoco.mj_camlight(self.world.model, self._data)
        return self._data

    def render(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """An RGB image (height, width, 3) of the world now, or with the positions ``qpos``; the data it
        shows stays in ``rendered``."""
        data = self.pose(qpos)
        self.rendered = data
        self.renderer.update_scene(data, self.camera_id, scene_option=self.option)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.view == "photo"
        return self.renderer.render()

    def camera(self, qpos: np.ndarray | None = None, data: mujoco.MjData | None = None) -> PinholeCamera:
        """The view's projection with the positions ``qpos``, or as in ``data`` (say, ``rendered``)."""
        data = self.pose(qpos) if data is None else data
        return PinholeCamera.of(self.world.model, data, self.camera_id, self.width, self.height)

    def segmentation(self, qpos: np.ndarray | None = None, hide_groups: tuple[int, ...] = ()) -> np.ndarray:
        """The geom id seen at each pixel (height, width), -1 for none; geoms of ``hide_groups`` left out."""
        data = self.pose(qpos)
        option = copy.copy(self.option)
        for group in hide_groups:
            option.geomgroup[group] = 0
        self.renderer.enable_segmentation_rendering()
        try:
            self.renderer.update_scene(data, self.camera_id, scene_option=option)
            ids = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        return np.where(ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), ids[..., 0], -1)

    def close(self) -> None:
        self.renderer.close()


def interpolate_pose(model: mujoco.MjModel, times: np.ndarray, poses: np.ndarray, t: float) -> np.ndarray:
    """The positions at time ``t`` between two recorded poses: linear for positions and joint angles, the
    normalised linear blend for the free joints' quaternions (recorded a second apart, they turn little)."""
    i = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1))
    if i == len(times) - 1 or t <= times[i]:
        return poses[i].copy()
    w = (t - times[i]) / (times[i + 1] - times[i])
    qpos = (1 - w) * poses[i] + w * poses[i + 1]
    for joint in np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE):
        adr = model.jnt_qposadr[joint] + 3
        a, b = poses[i, adr:adr + 4], poses[i + 1, adr:adr + 4]
        if a @ b < 0:
            b = -b
        quat = (1 - w) * a + w * b
        qpos[adr:adr + 4] = quat / np.linalg.norm(quat)
    return qpos


def save_png(path: Path, image: np.ndarray) -> None:
    """Write an RGB image to a PNG, whole or not at all (under ``name.partial.png`` until it is whole)."""
    import imageio.v3 as iio

    path = Path(path)
    tmp = path.with_name(f"{path.stem}.partial{path.suffix}")
    try:
        iio.imwrite(tmp, image, extension=".png")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def save_video(path: Path, frames, fps: int = 30) -> None:
    """Write RGB frames to an MP4 (H.264 through imageio's ffmpeg, its fast preset), whole or not at all."""
    import imageio.v2 as imageio

    path = Path(path)
    tmp = path.with_name(f"{path.stem}.partial{path.suffix}")
    try:
        with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=16,
                                ffmpeg_params=["-preset", "veryfast"]) as writer:
            for frame in frames:
                writer.append_data(frame)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
