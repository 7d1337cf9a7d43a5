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

from mjsim.ir import IRModel  # noqa: E402
from mjsim.khepera import Khepera  # noqa: E402
from mjsim.render import ArenaView  # noqa: E402
from mjsim.simulation import SENSING_PERIOD, SensedState, Simulation  # noqa: E402
from mjsim.truth import WorldTruth  # noqa: E402
from mjsim.world import World, WorldConfig, WorldError, build_world  # noqa: E402

__all__ = ["ArenaView", "IRModel", "Khepera", "SENSING_PERIOD", "SensedState", "Simulation", "World",
           "WorldConfig", "WorldError", "WorldTruth", "build_world"]
