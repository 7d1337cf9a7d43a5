"""The robot's figures, read from the compiled model, against shared/reference/khepera.md."""

import math

import mujoco
import pytest

from mjsim import assets

# Reference positions (mm) and measured peak headings (degrees), sensors 0..7.
SENSOR_XY = [(12, 24.5), (21, 18.5), (27, 7.5), (27, -7.5), (21, -18.5), (12, -24.5), (-26, -9), (-26, 9)]
PEAK_HEADING = [70, 43, 7, -15, -45, -76, -170, 166]


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))


@pytest.fixture(scope="module")
def data(model):
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    return d


def test_body_is_55_mm_across_and_sits_low(model):
    body = model.geom("body")
    assert body.size[0] == pytest.approx(0.0275)
    bottom = body.pos[2] - body.size[1]
    assert 0.0 < bottom <= 0.005


def test_wheels_radius_and_separation(data, model):
    for name in ("left_wheel", "right_wheel"):
        assert model.geom(name).size[0] == pytest.approx(0.0153 / 2)
    separation = data.xpos[model.body("left_wheel").id][1] - data.xpos[model.body("right_wheel").id][1]
    assert separation == pytest.approx(0.053)
    assert data.xpos[model.body("left_wheel").id][2] == pytest.approx(0.0153 / 2)  # wheels touch the floor


@pytest.mark.parametrize("k", range(8))
def test_ir_sensor_position_and_heading(data, model, k):
    cam = model.camera(f"ir_{k}").id
    x, y, z = data.cam_xpos[cam]
    assert (x * 1000, y * 1000) == pytest.approx(SENSOR_XY[k], abs=0.01)
    assert z == pytest.approx(0.0145)
    look = -data.cam_xmat[cam].reshape(3, 3)[:, 2]  # cameras look along their -z
    assert look[2] == pytest.approx(0.0, abs=1e-9)
    assert math.degrees(math.atan2(look[1], look[0])) == pytest.approx(PEAK_HEADING[k], abs=0.1)


def test_masses_are_plausible(model):
    total = model.body_subtreemass[model.body("khepera").id]
    assert 0.09 <= total <= 0.13  # 70 g base (unknown, Enki 80 g) plus a turret: see models/README.md
    arm = model.body_subtreemass[model.body("gripper_arm").id]
    assert 0.01 <= arm <= 0.03
    seed = mujoco.MjModel.from_xml_path(str(assets.SEED_XML))
    assert seed.body_subtreemass[seed.body("seed").id] == pytest.approx(0.003)
    assert seed.geom("seed").size[:2] * 2 == pytest.approx([0.016, 0.025])


def test_arm_range_maps_positions_0_to_255(model):
    low, high = model.joint("arm_lift").range
    assert low == 0.0
    assert math.degrees(high) == pytest.approx(255 * 0.784, abs=0.1)
