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
