"""The physical world of the Khepera experiments: worlds built with MjSpec, IR sensing, stepping, measuring."""

import os

# Offscreen rendering without a display: MuJoCo reads this when it is first imported. A user's own
# setting (osmesa, glfw) is kept.
os.environ.setdefault("MUJOCO_GL", "egl")

from mjsim.world import World, WorldConfig, WorldError, build_world

__all__ = ["World", "WorldConfig", "WorldError", "build_world"]
