"""The physical world of the Khepera experiments: worlds built with MjSpec, IR sensing, stepping, measuring."""

from mjsim.world import World, WorldConfig, WorldError, build_world

__all__ = ["World", "WorldConfig", "WorldError", "build_world"]
