"""The Khepera model in a scene of your own: one robot, then three, attached into an MjSpec with a box, and
stepped with random controls. Plain MuJoCo and the MJCF only (``models/khepera.xml``): none of this
project's simulation code.

Run it from the repository root: ``python examples/own_scene.py``.
"""

from pathlib import Path

import mujoco
import numpy as np

ROBOT = Path(__file__).resolve().parents[1] / "models" / "khepera.xml"


def scene(robots: int) -> mujoco.MjSpec:
    """A floor, a light, a 6 cm box and ``robots`` Kheperas in a row, each prefixed ``robot<i>/``."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_light(pos=[0, 0, 1.5], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.05])
    box = spec.worldbody.add_body(name="box", pos=[0.15, 0, 0.03])
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.03], mass=0.05, rgba=[0.8, 0.3, 0.2, 1])
    robot = mujoco.MjSpec.from_file(str(ROBOT))
    spec.option.integrator = robot.option.integrator  # the grasp's settings travel with the robot's file
    spec.option.cone, spec.option.impratio = robot.option.cone, robot.option.impratio
    spec.copy_during_attach = True
    for i in range(robots):
        frame = spec.worldbody.add_frame(pos=[0.0, 0.1 * (i - (robots - 1) / 2), 0.0])
        spec.attach(robot, prefix=f"robot{i}/", frame=frame)
    return spec


def step_randomly(model: mujoco.MjModel, seconds: float, rng: np.random.Generator) -> mujoco.MjData:
    """Random controls within each actuator's range, a new draw every 0.1 s; fails on any MuJoCo warning."""
    data = mujoco.MjData(model)
    low, high = model.actuator_ctrlrange.T
    for step in range(int(round(seconds / model.opt.timestep))):
        if step % int(round(0.1 / model.opt.timestep)) == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    warnings = {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(data.warning.number) if n}
    if warnings:
        raise RuntimeError(f"MuJoCo warned: {warnings}")
    return data


def main() -> None:
    rng = np.random.default_rng(0)
    for robots in (1, 3):
        model = scene(robots).compile()
        data = step_randomly(model, 5.0, rng)
        xy = [data.body(f"robot{i}/khepera").xpos[:2].round(3).tolist() for i in range(robots)]
        print(f"{robots} robot(s): {model.nu} actuators, {model.nsensor} sensors; after 5 s of random controls "
              f"the robots are at {xy} and the box at {data.body('box').xpos[:2].round(3).tolist()}, no warning")


if __name__ == "__main__":
    main()
