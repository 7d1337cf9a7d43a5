"""The Khepera as reinforcement-learning environments, built on ``mjsim.Simulation``.

- ``KheperaEnv``: one robot, a ``gymnasium.Env`` (registered as ``KheperaAvoid-v0`` and
  ``KheperaCluster-v0``);
- ``KheperaParallelEnv``: one agent per robot, a ``pettingzoo.ParallelEnv``.

Both step the robots in 20 ms control periods (``frame_skip`` of them a step), observe what a robot senses
and command what it commands (``mjsim.envs.core``: the spaces and their units), and reward a task:
``"avoid"`` (forward motion without touching anything) or ``"cluster"`` (the change of the mean cluster
size). ``gymnasium`` and ``pettingzoo`` are optional: ``pip install -e ".[envs]"``. Importing
``mjsim.envs.single`` registers the Gymnasium ids.
"""

from mjsim.envs.core import TASKS, EnvConfig

__all__ = ["EnvConfig", "KheperaEnv", "KheperaParallelEnv", "TASKS"]


def __getattr__(name):
    if name == "KheperaEnv":
        from mjsim.envs.single import KheperaEnv

        return KheperaEnv
    if name == "KheperaParallelEnv":
        from mjsim.envs.parallel import KheperaParallelEnv

        return KheperaParallelEnv
    raise AttributeError(f"module 'mjsim.envs' has no attribute {name!r}")

