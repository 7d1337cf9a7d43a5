"""Your own robot program in the arena, run by the platform, with every file of a run written.

The controller below sees only what a Khepera sees (``controllers.api``): it drives ahead and turns away
from whatever its front IR sensors read above a threshold, at random in a random direction. The experiment
names it by this file's path, so the runner builds one per robot (its keyword arguments from the
``controller`` table, and ``rng``, its own random generator). The run folder then reads like any other:

    khepera render out/examples/own_controller --video
    khepera measure out/examples/own_controller --from-images

Run it from the repository root: ``python examples/own_controller.py [OUT]``.
"""

import sys
from pathlib import Path

SEARCHING = "searching"  # what controllers.api.SEARCHING says: the behaviour of a robot looking around


class Wanderer:
    """Straight ahead at ``speed``; on the spot, to a random side, while anything is in front."""

    behaviours = (SEARCHING, "turning")

    def __init__(self, rng, speed=8, threshold=250):
        self.rng, self.speed, self.threshold = rng, speed, threshold
        self.reset()

    def reset(self):
        self.behaviour = SEARCHING
        self.side = 1

    def step(self, robot, time):
        front = robot.proximity()[:6]
        if max(front) > self.threshold:
            if self.behaviour != "turning":
                self.side = 1 if self.rng.random() < 0.5 else -1
            self.behaviour = "turning"
            robot.set_speed(-self.side * 5, self.side * 5)
        else:
            self.behaviour = SEARCHING
            robot.set_speed(self.speed, self.speed)


def spread(truth):
    """A measure of one's own: how far apart the robots are, on average, from their centre (m)."""
    xy = truth.robot_poses[:, :2]
    return {"robot_spread_m": float(((xy - xy.mean(axis=0)) ** 2).sum(axis=1).mean() ** 0.5)}


def main(out: Path) -> None:
    from experiments import Experiment, run_3d

    here = Path(__file__).resolve()
    experiment = Experiment(robots=3, seeds=10, duration=60, replications=2, seed=7,
                            controller={"class": f"{here}:Wanderer", "speed": 9},
                            measure=f"{here}:spread")
    run = run_3d(experiment, out, progress=False)
    meta = run.metadata
    print(f"{meta['replications_done']} replications of {meta['controller']['class']}: mean cluster size at the "
          f"end {meta['final_mean_cluster_size']}; behaviours {meta['behaviour_share'][0]}")
    print(f"wrote {out}/timeseries.csv (with robot_spread_m), encounters.csv, occupancy.csv, run.json, "
          f"the figure and pictures, and replications/")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/examples/own_controller"))
