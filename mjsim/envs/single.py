"""One Khepera as a ``gymnasium.Env``: ``KheperaAvoid-v0`` and ``KheperaCluster-v0``.

    import gymnasium
    import mjsim.envs.single  # registers the ids

    env = gymnasium.make("KheperaAvoid-v0", seeds=10, episode_seconds=30)
    observation, info = env.reset(seed=0)
    observation, reward, terminated, truncated, info = env.step(env.action_space.sample())

Observations, actions and rewards: ``mjsim.envs.core``. Keyword arguments are ``EnvConfig``'s (``task``,
``seeds``, ``arena``, ``episode_seconds``, ``frame_skip``, ``max_speed``, ...), and ``experiment=PATH``
takes the robots' world from an experiment file. The same seed gives the same episode.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from mjsim.envs.core import EnvConfig, Episode, Rendered, action_bounds, observation_bounds

IDS = {"KheperaAvoid-v0": "avoid", "KheperaCluster-v0": "cluster"}


class KheperaEnv(Rendered, gymnasium.Env):
    """One Khepera with its gripper in the walled arena, among seeds (``mjsim.envs.core`` says what it
    observes, commands and is rewarded for).

    Args:
      config: the settings; or give any of ``EnvConfig``'s fields as keyword arguments.
      experiment: an experiment file (or ``experiments.Experiment``) for the arena, seeds and duration.
      render_mode: None or "rgb_array" (the ``config.view`` camera, ``mjsim.render``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, config: EnvConfig | None = None, experiment=None, render_mode: str | None = None,
                 **settings):
        if config is None:
            config = EnvConfig.from_experiment(experiment, **settings) if experiment is not None \
                else EnvConfig(**settings)
        if config.robots != 1:
            raise ValueError("KheperaEnv drives one robot; for several use mjsim.envs.KheperaParallelEnv")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.observation_space = spaces.Box(*observation_bounds(config), dtype=np.float32)
        self.action_space = spaces.Box(*action_bounds(config), dtype=np.float32)
        self.episode: Episode | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.close()
        self.episode = Episode(self.config, int(self.np_random.integers(2**31 - 1)))
        return self.episode.observe()[0], {"time_s": 0.0}

    def step(self, action):
        if self.episode is None:
            raise RuntimeError("call reset before step")
        self.episode.act(0, action)
        reward = self.episode.step()[0]
        info = {"time_s": self.episode.sim.time, "touching": bool(self.episode.touch[0])}
        return self.episode.observe()[0], reward, False, self.episode.truncated, info


def register() -> None:
    for name, task in IDS.items():
        if name not in gymnasium.registry:
            gymnasium.register(id=name, entry_point="mjsim.envs.single:KheperaEnv", kwargs={"task": task})


register()
