"""Several Kheperas as a ``pettingzoo.ParallelEnv``: one agent per robot, ``robot_0`` ...

    from mjsim.envs import KheperaParallelEnv

    env = KheperaParallelEnv(task="cluster", robots=3, seeds=20, reward="per_robot")
    observations, infos = env.reset(seed=0)
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)

Every agent observes, commands and is rewarded as ``mjsim.envs.core`` says; all step together, in one world.
"""

from __future__ import annotations

import functools

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mjsim.envs.core import EnvConfig, Episode, Rendered, action_bounds, observation_bounds


class KheperaParallelEnv(Rendered, ParallelEnv):
    """Kheperas in the walled arena with seeds, one agent each.

    Args:
      config: the settings; or give any of ``EnvConfig``'s fields as keyword arguments (``robots``: the
        agents).
      experiment: an experiment file (or ``experiments.Experiment``) for the robots, arena, seeds, duration.
      render_mode: None or "rgb_array".
    """

    metadata = {"render_modes": ["rgb_array"], "name": "khepera_v0", "render_fps": 25}

    def __init__(self, config: EnvConfig | None = None, experiment=None, render_mode: str | None = None,
                 **settings):
        if config is None:
            config = EnvConfig.from_experiment(experiment, **settings) if experiment is not None \
                else EnvConfig(**{"robots": 3, **settings})
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(config.robots)]
        self.agents = []
        self.episode: Episode | None = None
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return spaces.Box(*observation_bounds(self.config), dtype=np.float32)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return spaces.Box(*action_bounds(self.config), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.close()
        self.episode = Episode(self.config, int(self._rng.integers(2**31 - 1)))
        self.agents = list(self.possible_agents)
        observations = dict(zip(self.agents, self.episode.observe()))
        return observations, {agent: {"time_s": 0.0} for agent in self.agents}

    def step(self, actions: dict):
        if self.episode is None or not self.agents:
            raise RuntimeError("call reset before step")
        for i, agent in enumerate(self.possible_agents):
            if agent in actions:
                self.episode.act(i, actions[agent])
        rewards = dict(zip(self.possible_agents, self.episode.step()))
        observations = dict(zip(self.possible_agents, self.episode.observe()))
        truncated = self.episode.truncated
        touching = self.episode.touch
        infos = {agent: {"time_s": self.episode.sim.time, "touching": bool(touching[i])}
                 for i, agent in enumerate(self.possible_agents)}
        terminations = {agent: False for agent in self.agents}
        truncations = {agent: truncated for agent in self.agents}
        if truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos
