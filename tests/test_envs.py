"""The Gymnasium and PettingZoo environments: the ecosystem's own checks, episodes replayed from their seed,
and rewards that mean what they say."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from mjsim.envs import EnvConfig, KheperaParallelEnv  # noqa: E402
from mjsim.envs.single import KheperaEnv  # noqa: E402


def test_gymnasiums_checker_passes_and_the_ids_are_registered():
    from gymnasium.utils.env_checker import check_env

    for name in ("KheperaAvoid-v0", "KheperaCluster-v0"):
        env = gymnasium.make(name, seeds=4, episode_seconds=1.0)
        check_env(env.unwrapped, skip_render_check=True)
        env.close()


def test_pettingzoos_parallel_api_test_passes():
    from pettingzoo.test import parallel_api_test

    for reward in ("shared", "per_robot"):
        parallel_api_test(KheperaParallelEnv(task="cluster", robots=3, seeds=8, arena=0.6, episode_seconds=2.0,
                                             reward=reward), num_cycles=60)


def rollout(env, seed, steps=150):
    observation, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [observation]
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        observation, reward, terminated, truncated, _ = env.step(action)
        trace += [observation, np.float32(reward)]
    return np.concatenate([np.ravel(t) for t in trace])


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    env = KheperaEnv(task="avoid", seeds=6, episode_seconds=5.0)
    first, again, other = rollout(env, 4), rollout(env, 4), rollout(env, 5)
    assert np.array_equal(first, again) and not np.array_equal(first, other)


def test_the_avoidance_reward_is_forward_motion_less_touching():
    env = KheperaEnv(task="avoid", seeds=0, episode_seconds=20.0)
    env.reset(seed=0)
    world = env.episode.world
    world.place_robot(0, 0.0, 0.0, 0.0)  # in the middle, facing east, 37 cm of free floor ahead
    env.episode._poses = env.episode._robot_poses()
    rewards = [env.step(np.array([10, 10, 0, 0], np.float32))[1] for _ in range(100)]
    assert np.mean(rewards[20:]) == pytest.approx(0.5, abs=0.05)  # half of max_speed 20, once up to speed
    backwards = [env.step(np.array([-20, -20, 0, 0], np.float32))[1] for _ in range(60)]
    assert np.mean(backwards[20:]) < -0.8
    world.place_robot(0, world.half_side - world.robot_radius - 0.002, 0.0, 0.0)  # nose to the east wall
    env.episode._poses = env.episode._robot_poses()
    pushing = [env.step(np.array([10, 10, 0, 0], np.float32)) for _ in range(20)]
    assert all(info["touching"] for *_, info in pushing[5:]) and np.mean([p[1] for p in pushing[5:]]) < -0.9


def test_observations_are_what_the_robot_senses_in_its_units():
    env = KheperaEnv(task="avoid", seeds=0, episode_seconds=5.0)
    observation, _ = env.reset(seed=1)
    assert observation.shape == (13,) and observation.dtype == np.float32
    assert observation[10] in (180, 181) and observation[11] == 0 and observation[12] == 0  # arm up, open, empty
    observation, *_ = env.step(np.array([10, 10, 1, 1], np.float32))  # arm down, fingers closing
    for _ in range(60):
        observation, *_ = env.step(np.array([0, 0, 1, 1], np.float32))
    assert observation[10] > 240 and observation[11] == 1
    robot = env.episode.robots[0]
    assert list(observation[:8]) == list(robot.proximity())


def test_the_clustering_reward_adds_up_to_the_change_of_the_mean_cluster_size():
    env = KheperaParallelEnv(task="cluster", robots=2, seeds=10, arena=0.4, episode_seconds=30.0)
    env.reset(seed=3)
    start = env.episode._size
    total = 0.0
    while env.agents:
        _, rewards, _, truncations, _ = env.step({a: np.array([12, 10, 0, 0], np.float32) for a in env.agents})
        total += rewards["robot_0"]
        assert rewards["robot_0"] == rewards["robot_1"]  # shared
    assert total == pytest.approx(env.episode._size - start, abs=1e-9)


def test_experiment_files_and_rendering():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    config = EnvConfig.from_experiment(root / "experiments/paper/fig10_10_seeds.toml", task="cluster")
    assert (config.robots, config.seeds, config.episode_seconds) == (3, 10, 1200.0)
    env = KheperaEnv(render_mode="rgb_array", seeds=3, episode_seconds=1.0)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.std() > 5
    env.close()
    with pytest.raises(ValueError, match="task must be"):
        EnvConfig(task="dance")
    with pytest.raises(ValueError, match="one robot"):
        KheperaEnv(robots=2)
