"""Learn obstacle avoidance on the Khepera with PPO (Stable-Baselines3), and set the learning curve beside a
random policy and the Braitenberg template controller.

The environment is ``KheperaAvoid-v0`` (``mjsim.envs``): one robot among 10 seeds in the 80 cm arena,
rewarded for its forward speed and penalised for touching anything, one decision every 100 ms
(``frame_skip`` 5), episodes of 20 s. The policy sees the observation scaled to 0..1 and acts in -1..1
(rescaled to the robot's wheel speeds, arm and fingers). Every ``--every`` training steps the policy is
evaluated, deterministically, on the same 4 episodes (seeds 1000 to 1003), as are a random policy and
``controllers.braitenberg.BraitenbergAvoider`` driven through the same environment.

Needs the optional extra: ``pip install -e ".[learn]"`` (Stable-Baselines3 and PyTorch, CPU is enough).
Run it from the repository root: ``python examples/train_avoidance.py [OUT] [--steps 40000]``; it writes
``learning_curve.csv`` and ``learning_curve.png`` into OUT (default ``out/examples/train_avoidance``).
"""

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

EVALUATION_SEEDS = (1000, 1001, 1002, 1003)
SETTINGS = {"task": "avoid", "seeds": 10, "episode_seconds": 20.0, "frame_skip": 5, "max_speed": 20}


def make_env():
    """The environment as the policy sees it: observations in 0..1, actions in -1..1."""
    import gymnasium
    from gymnasium.wrappers import RescaleAction, TransformObservation

    import mjsim.envs.single  # noqa: F401 (registers the ids)

    env = gymnasium.make("KheperaAvoid-v0", **{k: v for k, v in SETTINGS.items() if k != "task"})
    low, high = env.observation_space.low, env.observation_space.high
    scaled = gymnasium.spaces.Box(0.0, 1.0, shape=low.shape, dtype=np.float32)
    env = TransformObservation(env, lambda o: ((o - low) / (high - low)).astype(np.float32), scaled)
    return RescaleAction(env, np.full(4, -1.0, np.float32), np.full(4, 1.0, np.float32))


class BraitenbergPolicy:
    """The template controller driving the robot through the environment: it reads the observation as the
    robot's sensors and its commands become the action."""

    def __init__(self, env):
        from controllers.braitenberg import BraitenbergAvoider

        self.controller = BraitenbergAvoider(speed=SETTINGS["max_speed"])  # as fast as the policy may go
        inner = env.unwrapped.observation_space
        self.low, self.high = inner.low, inner.high
        self.max_speed = SETTINGS["max_speed"]

    def __call__(self, observation):
        raw = observation * (self.high - self.low) + self.low
        robot = _Robot(raw)
        self.controller.step(robot, 0.0)
        left, right = robot.speed
        return np.array([left / self.max_speed, right / self.max_speed, -1.0, -1.0], dtype=np.float32)


class _Robot:
    """The sensors of one observation and a place for the commands: what ``controllers.api.Khepera`` offers."""

    def __init__(self, raw):
        self.raw, self.speed = raw, (0, 0)

    def proximity(self):
        return tuple(int(v) for v in self.raw[:8])

    def set_speed(self, left, right):
        self.speed = (max(-20, min(20, left)), max(-20, min(20, right)))

    def set_arm_position(self, position):
        pass

    def set_fingers(self, closed):
        pass


def evaluate(env, policy) -> float:
    """The mean return of ``policy`` (observation -> action) over the evaluation episodes."""
    returns = []
    for seed in EVALUATION_SEEDS:
        observation, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(policy(observation))
            total += reward
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path, default=Path("out/examples/train_avoidance"))
    parser.add_argument("--steps", type=int, default=40000, help="training steps (default 40000)")
    parser.add_argument("--every", type=int, default=4000, help="training steps between evaluations")
    args = parser.parse_args(argv)
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError:
        sys.exit("This example needs Stable-Baselines3 and PyTorch: pip install -e \".[learn]\"")
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    evaluation = make_env()
    rng = np.random.default_rng(0)
    random_return = evaluate(evaluation, lambda o: rng.uniform(-1, 1, 4).astype(np.float32))
    braitenberg_return = evaluate(evaluation, BraitenbergPolicy(evaluation))
    train = make_env()
    model = PPO("MlpPolicy", train, n_steps=1000, batch_size=100, learning_rate=3e-4, gamma=0.98, seed=0,
                verbose=0, device="cpu")
    rows = [(0, evaluate(evaluation, lambda o: model.predict(o, deterministic=True)[0]))]
    while rows[-1][0] < args.steps:
        model.learn(args.every, reset_num_timesteps=False)
        rows.append((model.num_timesteps, evaluate(evaluation, lambda o: model.predict(o, deterministic=True)[0])))
        print(f"  {rows[-1][0]:6d} steps: PPO {rows[-1][1]:7.1f}", flush=True)
    with open(args.out / "learning_curve.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["steps", "ppo_return", "random_return", "braitenberg_return"])
        for steps, value in rows:
            writer.writerow([steps, f"{value:.3f}", f"{random_return:.3f}", f"{braitenberg_return:.3f}"])
    _plot(args.out / "learning_curve.png", rows, random_return, braitenberg_return)
    print(f"PPO on KheperaAvoid-v0, {args.steps} steps in {(time.perf_counter() - started) / 60:.1f} minutes: "
          f"return {rows[-1][1]:.1f} (random {random_return:.1f}, Braitenberg template {braitenberg_return:.1f}, "
          f"at most {SETTINGS['episode_seconds'] / 0.1:.0f}); wrote {args.out}/learning_curve.csv and .png")


def _plot(path: Path, rows, random_return: float, braitenberg_return: float) -> None:
    from experiments import plotting

    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    steps, values = zip(*rows)
    ax.plot(steps, values, "o-", color="C0", label="PPO (deterministic policy)")
    ax.axhline(braitenberg_return, color="C2", ls="--", label="Braitenberg template")
    ax.axhline(random_return, color="C3", ls=":", label="random policy")
    ax.set_xlabel("training steps (100 ms each)")
    ax.set_ylabel("return over a 20 s episode (mean of 4)")
    ax.set_title("Learning to avoid obstacles: KheperaAvoid-v0, 10 seeds, 80 cm arena")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    plotting.save(fig, path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
