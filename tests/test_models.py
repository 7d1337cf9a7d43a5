"""Menagerie-style checks: every scene in models/ steps with random controls and raises no MuJoCo warning."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from conftest import warnings_of

MODELS = Path(__file__).resolve().parent.parent / "models"
SCENES = sorted(MODELS.glob("*.xml"))


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_scene_steps_with_random_controls(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    for _ in range(int(2.0 / model.opt.timestep)):
        if model.nu:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert warnings_of(data) == {}
    assert np.all(np.isfinite(data.qpos))


def test_two_kheperas_in_a_users_own_scene():
    """The robot file drops into any MjSpec scene, as often as wanted, with a prefix each."""
    scene = mujoco.MjSpec.from_string("""
      <mujoco>
        <option timestep="0.004" integrator="implicitfast" cone="elliptic" impratio="100"/>
        <worldbody>
          <light pos="0 0 1"/>
          <geom name="ground" type="plane" size="1 1 0.1"/>
          <geom name="box" type="box" size="0.02 0.02 0.02" pos="0.2 0 0.02"/>
        </worldbody>
      </mujoco>""")
    scene.copy_during_attach = True
    robot = mujoco.MjSpec.from_file(str(MODELS / "khepera.xml"))
    for i, y in enumerate((-0.1, 0.1)):
        frame = scene.worldbody.add_frame(pos=[0, y, 0])
        scene.attach(robot, prefix=f"k{i}/", frame=frame)
    model = scene.compile()
    data = mujoco.MjData(model)
    for i in range(2):
        data.ctrl[model.actuator(f"k{i}/left_wheel").id] = 10.0
        data.ctrl[model.actuator(f"k{i}/right_wheel").id] = 10.0
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert warnings_of(data) == {}
    for i in range(2):
        assert data.xpos[model.body(f"k{i}/khepera").id][0] > 0.1  # both drove forward
    assert model.sensor("k1/ir_3").dim[0] == model.cam_resolution[model.camera("k1/ir_3").id].prod()


GEOM_PHYSICS = ("type", "size", "contype", "conaffinity", "condim", "friction", "priority", "solref", "solimp",
                "margin", "gap")


def test_the_scenes_seeds_and_walls_are_those_of_seed_xml_and_of_the_worlds_built():
    from mjsim import WorldConfig, build_world

    scene = mujoco.MjModel.from_xml_path(str(MODELS / "scene.xml"))
    seed = mujoco.MjModel.from_xml_path(str(MODELS / "seed.xml"))
    mine = seed.geom("seed")
    seeds = [g for g in range(scene.ngeom) if scene.body(scene.geom_bodyid[g]).name.startswith("seed_")]
    assert len(seeds) == 4
    for g in seeds:
        for name in GEOM_PHYSICS:
            assert np.array_equal(np.ravel(getattr(scene, f"geom_{name}")[g]), np.ravel(getattr(mine, name))), name
        assert scene.body_mass[scene.geom_bodyid[g]] == pytest.approx(seed.body("seed").mass[0])
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=0))
    for wall in ("wall_north", "wall_east"):
        a, b = scene.geom(wall), world.model.geom(wall)
        for name in ("size", "pos", "contype", "conaffinity"):
            assert np.allclose(getattr(a, name), getattr(b, name)), (wall, name)
    assert scene.opt.timestep == world.model.opt.timestep
    for name in ("integrator", "cone", "impratio"):
        assert getattr(scene.opt, name) == getattr(world.model.opt, name), name


def test_the_home_keyframe_is_how_a_world_starts_its_robots():
    from mjsim import Simulation, WorldConfig, build_world

    robot = mujoco.MjModel.from_xml_path(str(MODELS / "khepera.xml"))
    home = robot.key("home")
    for a in range(robot.nu):  # every filtered servo starts at its target
        if robot.actuator_actadr[a] >= 0:
            assert home.act[robot.actuator_actadr[a]] == home.ctrl[a], robot.actuator(a).name
    world = build_world(WorldConfig(arena=0.8, robots=2, seeds=3, seed=1))
    model, data = world.model, world.data
    for prefix in world.robot_prefixes:
        for name in ("arm_lift", "left_finger", "right_finger"):
            joint, actuator = model.joint(prefix + name), model.actuator(prefix + name)
            assert data.qpos[joint.qposadr[0]] == home.qpos[robot.joint(name).qposadr[0]]
            assert data.act[model.actuator_actadr[actuator.id]] == data.ctrl[actuator.id] == home.ctrl[
                robot.actuator(name).id]
    sim = Simulation(world, np.random.default_rng(0))
    finger = model.joint("robot0/left_finger").qposadr[0]
    lowest = data.qpos[finger]
    for _ in range(50):  # the first second: the open fingers stay open (they used to snap shut to 5 mm)
        sim.tick()
        lowest = min(lowest, data.qpos[finger])
    assert lowest > 0.0245
    assert sim.robots[0].arm_position() in (180, 181) and not sim.robots[0].fingers_closed()


def test_an_ir_sensors_rays_come_in_image_order_and_the_lowest_row_reads_the_floor():
    spec = mujoco.MjSpec.from_file(str(MODELS / "khepera.xml"))
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])

    def rays(spec):
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        mujoco.mj_forward(model, data)
        adr = model.sensor_adr[model.sensor("ir_2").id]
        return data.sensordata[adr:adr + 27].reshape(3, 9)

    floor = rays(spec)
    assert np.all(floor[:2] == -1) and np.all((floor[2] > 0.069) & (floor[2] < 0.092))
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.02, 0.05], pos=[0.06, -0.03, 0.05])
    right = rays(spec)  # a box to the robot's right: the image's right columns
    assert np.all(right[:2, 7:] > 0) and np.all(right[:2, :7] == -1)


def test_the_model_says_its_version():
    from mjsim import assets

    assert assets.model_version() == "0.1.6"
    assert "## 0.1.6" in (MODELS / "CHANGELOG.md").read_text()
