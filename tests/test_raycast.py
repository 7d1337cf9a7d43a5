"""The IR rays' caster against MuJoCo's own ray-geom intersections, hit for hit."""

import mujoco
import numpy as np
import pytest

from mjsim import WorldConfig, build_world, raycast
from mjsim.ir import MAX_RANGE, IRSensors, _ray_visible_geoms

PRIMITIVES = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0.5 0.5 0.1"/>
    <body name="sphere" pos="0.05 0.02 0.03"><freejoint/><geom type="sphere" size="0.01"/></body>
    <body name="capsule" pos="-0.04 0.05 0.02"><freejoint/><geom type="capsule" size="0.008 0.015"/></body>
    <body name="cylinder" pos="0.02 -0.06 0.02"><freejoint/><geom type="cylinder" size="0.008 0.0125"/></body>
    <body name="box" pos="-0.05 -0.03 0.03"><freejoint/><geom type="box" size="0.02 0.005 0.01"/></body>
    <body name="ellipsoid" pos="0.03 0.04 0.03"><freejoint/><geom type="ellipsoid" size="0.015 0.008 0.003"/></body>
  </worldbody>
</mujoco>
"""


def oracle(model, data, geoms, owner, robot, origin, direction):
    """Nearest hit by ``mju_rayGeom`` over the geoms a sensor tries: not its robot's own, and planes or
    geoms whose bounding sphere comes within ``MAX_RANGE`` (``mj_multiRay``'s rule)."""
    best, best_geom = -1.0, -1
    for g, own in zip(geoms, owner):
        plane = model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
        if own == robot or (not plane and np.linalg.norm(data.geom_xpos[g] - origin) > MAX_RANGE
                            + model.geom_rbound[g]):
            continue
        x = mujoco.mju_rayGeom(data.geom_xpos[g], data.geom_xmat[g], model.geom_size[g], origin, direction,
                               int(model.geom_type[g]))
        if x >= 0 and (best < 0 or x < best):
            best, best_geom = x, g
    return best_geom, best


def multiray(model, data, origin, directions, exclude):
    """Normals (n, 3), geom ids and distances of the nearest hits by ``mj_multiRay``, all groups."""
    n = directions.shape[0]
    normal, dist, geomid = np.zeros(3 * n), np.zeros(n), np.zeros(n, np.int32)
    mujoco.mj_multiRay(model, data, origin, directions.reshape(-1), None, 1, exclude, geomid, dist, normal,
                       n, MAX_RANGE)
    return normal.reshape(n, 3), geomid, dist


def cast_all(model, data, geoms, owner, origins, directions, robots):
    """``raycast.cast`` from sensors at ``origins`` whose frames are the world's."""
    out = [np.zeros(directions.shape), np.zeros(directions.shape[:2], dtype=np.int64),
           np.zeros(directions.shape[:2]), np.zeros(directions.shape[:2])]
    cam_xmat = np.tile(np.eye(3).reshape(1, 9), (len(origins), 1))
    raycast.cast(np.arange(len(origins)), origins, cam_xmat, directions, robots, geoms,
                 model.geom_type[geoms].astype(np.int64), model.geom_size[geoms], model.geom_rbound[geoms],
                 owner, data.geom_xpos, data.geom_xmat, MAX_RANGE, *out)
    assert np.array_equal(out[0], directions)
    return out[1:]


def test_every_primitive_in_random_poses_against_mju_raygeom():
    model = mujoco.MjModel.from_xml_string(PRIMITIVES)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    geoms = np.arange(model.ngeom, dtype=np.int64)
    owner = np.full(model.ngeom, -1, dtype=np.int64)
    hits = 0
    for _ in range(20):
        for j in range(model.njnt):
            adr = model.jnt_qposadr[j]
            data.qpos[adr:adr + 3] = rng.uniform(-0.06, 0.06, 3) + [0, 0, 0.04]
            quat = rng.normal(size=4)
            data.qpos[adr + 3:adr + 7] = quat / np.linalg.norm(quat)
        mujoco.mj_kinematics(model, data)
        origins = rng.uniform(-0.1, 0.1, (4, 3)) + [0, 0, 0.1]
        directions = rng.normal(size=(4, 200, 3))
        directions /= np.linalg.norm(directions, axis=2, keepdims=True)
        geom, dist, cos = cast_all(model, data, geoms, owner, origins, directions, np.zeros(4, np.int64))
        for s in range(4):
            normal, mj_geom, _ = multiray(model, data, origins[s], directions[s], exclude=-1)
            for r in range(200):
                expected = oracle(model, data, geoms, owner, 0, origins[s], directions[s, r])
                assert geom[s, r] == expected[0] == mj_geom[r]
                assert dist[s, r] == pytest.approx(expected[1], abs=1e-12)
                if expected[0] >= 0:
                    hits += 1
                    assert cos[s, r] == pytest.approx(abs(normal[r] @ directions[s, r]), abs=1e-9)
    assert hits > 1000  # the rays did meet the geoms, many of them


def test_the_ir_sensors_hits_in_a_run_against_mju_raygeom_and_mj_multiray_normals():
    world = build_world(WorldConfig(arena=0.8, robots=3, seeds=20, seed=4))
    model, data = world.model, world.data
    rng = np.random.default_rng(0)
    sensors = IRSensors(world, rng)
    seeds = world.seed_body_ids
    for i, body in enumerate(seeds[:6]):  # a few seeds lying around robot 0, some of them tipped over
        joint = model.body_jntadr[body]
        adr = model.jnt_qposadr[joint]
        x, y = data.xpos[world.robot_body_ids[0]][:2] + rng.uniform(-0.08, 0.08, 2)
        quat = [1, 0, 0, 0] if i % 2 else [np.cos(0.7), np.sin(0.7), 0, 0]
        data.qpos[adr:adr + 7] = [x, y, 0.02, *quat]
    mujoco.mj_forward(model, data)
    sensors.cast()
    geoms, owner = sensors._geoms, world.geom_robot[sensors._geoms]
    origins = data.cam_xpos[sensors._cams.reshape(-1)]
    directions = sensors.hit_direction
    local = np.stack([lobe.directions for lobe in sensors.lobes] * world.n_robots)
    to_world = data.cam_xmat[sensors._cams.reshape(-1)].reshape(-1, 3, 3)
    assert np.allclose(directions, np.einsum("sij,snj->sni", to_world, local), atol=1e-12)
    compared = 0
    for s in range(origins.shape[0]):
        robot = s // 8
        normal, geomid, _ = multiray(model, data, origins[s], directions[s], int(world.robot_body_ids[robot]))
        for r in range(directions.shape[1]):
            expected = oracle(model, data, geoms, owner, robot, origins[s], directions[s, r])
            assert sensors.hit_geom[s, r] == expected[0]
            assert sensors.hit_distance[s, r] == pytest.approx(expected[1], abs=1e-12)
            if expected[0] >= 0 and geomid[r] == expected[0]:
                cos = abs(normal[r] @ directions[s, r])
                assert sensors.hit_cosine[s, r] == pytest.approx(cos, abs=1e-9)
                compared += 1
    assert compared > 200


def test_a_mesh_the_rays_would_see_is_refused_in_one_sentence():
    model = mujoco.MjModel.from_xml_string("""
    <mujoco><asset><mesh name="tetra" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
      <worldbody><geom type="mesh" mesh="tetra" group="0"/><geom type="mesh" mesh="tetra" group="2"/>
      </worldbody></mujoco>""")
    with pytest.raises(ValueError, match="mesh.*group 2"):
        _ray_visible_geoms(model)
    model.geom_group[0] = 2
    assert _ray_visible_geoms(model).size == 0
