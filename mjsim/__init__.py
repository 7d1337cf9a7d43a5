"""The physical world of the Khepera experiments: worlds built with MjSpec, IR sensing, stepping, measuring.

What a script needs::

    import numpy as np
    from mjsim import Simulation, WorldConfig, build_world

    world = build_world(WorldConfig(robots=1, seeds=5, seed=0))
    sim = Simulation(world, np.random.default_rng(0))   # no controllers: drive the robots by hand
    robot = sim.robots[0]                               # mjsim.Khepera, in Khepera units
    robot.set_speed(10, 10)
    sim.run(1.0)
    robot.proximity(), robot.encoders()

- ``build_world``, ``WorldConfig``, ``World``: the walled arena with robots and seeds (``mjsim.world``);
- ``Simulation``: stepping it, the robots' sensing and their controllers (``mjsim.simulation``);
- ``Khepera``: one robot in Khepera units (``mjsim.khepera``; ``controllers.api`` documents it);
- ``WorldTruth``: the world's ground truth at a moment, for one's own measurements (``mjsim.truth``);
- ``ArenaView``: offscreen pictures through the plan view and the photo view (``mjsim.render``);
- ``IRModel``: the IR sensors' model (``mjsim.ir``).
"""

import os

# Offscreen rendering without a display: MuJoCo reads this when it is first imported. A user's own
# setting (osmesa, glfw) is kept.
os.environ.setdefault("MUJOCO_GL", "egl")

# The names below are loaded when first used (PEP 562), so that a light submodule (``mjsim.assets``, for
# the model's version) does not load MuJoCo and the compiled sensors with it.
_WHERE = {"IRModel": "mjsim.ir", "Khepera": "mjsim.khepera", "ArenaView": "mjsim.render",
          "SENSING_PERIOD": "mjsim.simulation", "SensedState": "mjsim.simulation", "Simulation": "mjsim.simulation",
          "WorldTruth": "mjsim.truth", "World": "mjsim.world", "WorldConfig": "mjsim.world",
          "WorldError": "mjsim.world", "build_world": "mjsim.world"}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'mjsim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
