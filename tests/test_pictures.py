"""Pictures: the scene's cameras, rendering from records, and clusters measured from pictures."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from mjsim import WorldConfig, build_world, render, vision
from mjsim.clusters import measure, seed_centres


def world_of(robots=1, seeds=0, arena=0.8, seed=3):
    return build_world(WorldConfig(arena=arena, robots=robots, seeds=seeds, seed=seed))


@pytest.mark.parametrize("view", ["top", "photo"])
def test_the_cameras_are_in_the_scene_and_frame_the_whole_arena(view):
    for arena in (0.8, 1.13):
        world = world_of(arena=arena)
        name = render.VIEWS[view][0]
        assert world.model.camera(name).id >= 0  # named in the compiled model, for the viewer too
        camera = render.ArenaView(world, view)
        try:
            projection = camera.camera()
            h = world.half_side
            corners = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (0.0, 0.08)])
            pixels = projection.project(corners)
            assert np.all(pixels[:, 0] > 0) and np.all(pixels[:, 0] < camera.width), (arena, pixels)
            assert np.all(pixels[:, 1] > 0) and np.all(pixels[:, 1] < camera.height), (arena, pixels)
        finally:
            camera.close()


def test_rendering_from_recorded_poses_equals_the_live_render():
    world = world_of(robots=2, seeds=6)
    world.data.ctrl[:2] = 40.0  # robot 0's wheels: it drives off
    mujoco.mj_step(world.model, world.data, nstep=200)
    mujoco.mj_forward(world.model, world.data)  # positions of the state now (mj_step leaves them a step behind)
    for view in ("top", "photo"):
        camera = render.ArenaView(world, view, size=(320, 240))
        try:
            live = camera.render()
            recorded = camera.render(world.data.qpos.copy())
            assert np.array_equal(live, recorded), view
        finally:
            camera.close()


def test_an_annotated_frame_draws_only_rings_over_the_view_and_the_rest_beside_it(tmp_path):
    from experiments.runs import run_3d
    from experiments.experiment import Experiment
    from experiments.pictures import RunRecord, annotated

    run_3d(Experiment(robots=2, seeds=5, duration=4.0), tmp_path / "run", progress=False)
    record = RunRecord.open(tmp_path / "run")
    for view, size in (("top", (640, 640)), ("photo", (864, 640))):
        camera = render.ArenaView(record.world, view, size=size)
        try:
            plain = camera.render(record.qpos(4.0))
            frame = annotated(plain.copy(), camera, record, 4.0)
            projection = camera.camera(data=camera.rendered)
            centres = camera.rendered.xpos[record.world.robot_body_ids].copy()
            centres[:, 2] = 0.05
            pixels = projection.project(centres)
            reach = np.linalg.norm(projection.project(centres + [record.world.robot_radius + 0.03, 0, 0]) - pixels,
                                   axis=1)
        finally:
            camera.close()
        height, width = plain.shape[:2]
        assert frame.shape[0] == height and frame.shape[1] > width and frame.shape[1] % 16 == 0, view
        rows, columns = np.mgrid[0:height, 0:width]
        near_a_robot = np.zeros((height, width), bool)
        for (u, v), r in zip(pixels, reach):
            near_a_robot |= (columns - u) ** 2 + (rows - v) ** 2 <= r ** 2
        changed = np.any(frame[:, :width] != plain, axis=2)
        assert changed.any() and not changed[~near_a_robot].any(), view  # the rings, and nothing else
        panel = frame[:, width:]
        assert np.all(panel == 255, axis=2).any(), view  # its white text


def test_interpolated_poses_keep_unit_quaternions_and_the_records_themselves():
    world = world_of(robots=1, seeds=2)
    a = world.data.qpos.copy()
    world.place_robot(0, 0.1, 0.05, 1.0)
    b = world.data.qpos.copy()
    times, poses = np.array([0.0, 1.0]), np.array([a, b])
    assert np.array_equal(render.interpolate_pose(world.model, times, poses, 0.0), a)
    assert np.array_equal(render.interpolate_pose(world.model, times, poses, 1.0), b)
    middle = render.interpolate_pose(world.model, times, poses, 0.5)
    adr = world.model.jnt_qposadr[world.model.body_jntadr[world.robot_body_ids[0]]]
    assert np.linalg.norm(middle[adr + 3:adr + 7]) == pytest.approx(1.0)
    assert middle[adr:adr + 2] == pytest.approx((a[adr:adr + 2] + b[adr:adr + 2]) / 2)


def lay(world, seed, x, y, lying=False, heading=0.0):
    """Put a seed at (x, y), standing, or lying on its side along ``heading``."""
    model, data = world.model, world.data
    adr = model.jnt_qposadr[model.body_jntadr[world.seed_body_ids[seed]]]
    if not lying:
        world.place_seed(seed, x, y)
        return
    # lying: the axis horizontal along heading; the body frame sits at the bottom face's middle
    half = world.seed_height / 2
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.array([0.0, math.pi / 2, heading]), "xyz")
    axis = np.array([math.cos(heading), math.sin(heading), 0.0])
    bottom = np.array([x, y, world.seed_radius]) - axis * half
    data.qpos[adr:adr + 3] = bottom
    data.qpos[adr + 3:adr + 7] = quat
    mujoco.mj_forward(model, data)


LAYOUTS = {
    "standing, apart": [(0.0, 0.0, False), (0.1, 0.05, False), (-0.2, 0.15, False)],
    "lying, apart": [(0.05, -0.1, True), (-0.1, 0.1, True)],
    "touching in a row": [(0.0, 0.0, False), (0.016, 0.0, False), (0.032, 0.0, False), (0.048, 0.0, False)],
    "touching, standing and lying": [(0.0, 0.1, False), (0.0215, 0.1, True), (-0.016, 0.1, False)],
    "beside a wall": [(0.3915, 0.0, False), (-0.3915, 0.2, False), (0.1, -0.3915, False)],
    "beside a robot": [(-0.2 + 0.0275 + 0.009, -0.25, False), (-0.2, -0.25 + 0.0275 + 0.009, False)],
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_the_vision_finds_every_seed_laid_out_by_hand(layout):
    placed = LAYOUTS[layout]
    world = world_of(robots=1, seeds=len(placed))
    world.place_robot(0, -0.2, -0.25, math.pi)  # facing away: its gripper over no seed
    for i, (x, y, lying) in enumerate(placed):
        lay(world, i, x, y, lying)
    camera = render.ArenaView(world, "top", size=(1280, 1280))
    try:
        seen = vision.measure(camera.render(), camera.camera(), world.half_side)
    finally:
        camera.close()
    truth = measure(seed_centres(world))
    assert len(seen.seeds) == len(placed), layout
    assert seen.n_clusters == truth.n_clusters, layout
    found = np.array([[s.x, s.y] for s in seen.seeds])
    for i, (x, y, lying) in enumerate(placed):
        centre = seed_centres(world)[i, :2]
        nearest = int(np.argmin(np.linalg.norm(found - centre, axis=1)))
        assert np.linalg.norm(found[nearest] - centre) < 0.004, (layout, i)
        assert seen.seeds[nearest].lying == lying, (layout, i)


#: Seeds as a reference run left them at 750 s (replication 0): a lying seed with a standing one against its
#: side, whose blob once showed two ridges, so the lying seed was counted twice. Free joints' qpos.
AGAINST_A_LYING_SEED = [[0.03212, -0.30975, 0.00797, 0.33279, 0.50329, -0.49669, -0.6239],
                        [0.02053, -0.28953, 0.0, 0.71389, 0.0, 0.0, -0.70025]]


def test_a_lying_seed_touched_on_its_side_is_one_seed():
    world = world_of(robots=1, seeds=2)
    world.place_robot(0, -0.2, 0.25, math.pi)
    model, data = world.model, world.data
    for i, pose in enumerate(AGAINST_A_LYING_SEED):
        adr = model.jnt_qposadr[model.body_jntadr[world.seed_body_ids[i]]]
        data.qpos[adr:adr + 7] = pose
    mujoco.mj_forward(model, data)
    camera = render.ArenaView(world, "top", size=(1280, 1280))
    try:
        seen = vision.measure(camera.render(), camera.camera(), world.half_side)
    finally:
        camera.close()
    assert sorted(s.lying for s in seen.seeds) == [False, True]
    assert seen.n_clusters == 1


def test_a_seed_held_in_a_gripper_is_not_counted():
    world = world_of(robots=1, seeds=2)
    from experiments.studies.grip_creep import grip_a_seed

    world, sim = grip_a_seed(np.random.default_rng(0), 0.0, 0.0, 0.0)
    assert seed_centres(world)[0, 2] > 0.02  # held up
    camera = render.ArenaView(world, "top", size=(1280, 1280))
    try:
        seen = vision.measure(camera.render(), camera.camera(), world.half_side)
    finally:
        camera.close()
    assert len(seen.seeds) == world.config.seeds - 1 and seen.in_grippers == 1


def test_a_photograph_from_above_measures_with_its_scale():
    scale = vision.PlanScale(metres_per_pixel=0.001, centre_pixel=(400.0, 300.0))
    points = np.array([[0.1, 0.05, 0.0], [-0.2, -0.1, 0.0]])
    assert scale.to_plane(scale.project(points))[:, :2] == pytest.approx(points[:, :2])
    image = np.full((600, 800, 3), 140, np.uint8)  # a grey floor
    import cv2

    for x, y in ((0.0, 0.0), (0.016, 0.0), (0.2, 0.1)):  # three standing seeds, seen from straight above
        u, v = scale.project(np.array([[x, y, 0.0]]))[0]
        cv2.circle(image, (int(round(u)), int(round(v))), 8, (230, 180, 110), -1)
    seen = vision.measure(image, scale, half_side=0.29)
    assert len(seen.seeds) == 3 and seen.n_clusters == 2


def test_the_vision_summary_compares_with_all_seeds_and_with_those_in_sight():
    from experiments.studies.vision_check import Moment, summarise

    # replication, time, seen, clusters seen, size seen, on the floor, hidden, size, size of those in sight, covered
    moments = [Moment(0, 0.0, 20, 10, 2.0, 20, 0, 2.0, 2.0, 0, False),  # all seen
               Moment(0, 10.0, 19, 10, 1.9, 20, 1, 1.92, 1.9, 1, False),  # one covered: right, 1 % off the whole
               Moment(0, 20.0, 18, 10, 1.8, 20, 1, 2.0, 1.9, 0, False)]  # one at a gripper, and one more missed
    summary = summarise(moments)
    assert summary["count_right"] == pytest.approx(2 / 3)
    followed = [dataclasses.replace(m, tracked=True) for m in moments]  # then every seed on the floor counts
    assert summarise(followed)["count_right"] == pytest.approx(1 / 3)
    assert summary["count_right_with_none_hidden"] == 1.0 and summary["count_right_with_one_hidden"] == 0.5
    assert summarise(moments[:1])["count_right_with_one_hidden"] is None
    assert summary["size_within_5_percent"] == pytest.approx(2 / 3)  # 0 %, 1 %, 10 % off
    assert summary["size_within_5_percent_of_visible"] == pytest.approx(2 / 3)  # 0 %, 0 %, 5.3 % off
    assert summary["moments_with_hidden_seeds"] == pytest.approx(2 / 3)
    assert summary["moments_with_covered_seeds"] == pytest.approx(1 / 3)


def test_a_seed_a_robot_covers_is_counted_where_it_was_seen_until_its_place_shows_empty():
    world = world_of(robots=1, seeds=2)
    world.place_robot(0, -0.2, -0.25, math.pi)
    lay(world, 0, 0.1, 0.1, False)
    lay(world, 1, -0.1, 0.2, False)
    tracker = vision.SeedTracker(world.half_side)
    camera = render.ArenaView(world, "top", size=(1280, 1280))
    try:
        def frame():
            return tracker.update(camera.render(), camera.camera())

        assert len(frame().seeds) == 2
        world.place_robot(0, 0.1, 0.1, 0.0)  # its body over the first seed
        assert len(vision.measure(camera.render(), camera.camera(), world.half_side).seeds) == 1
        seen = frame()
        assert len(seen.seeds) == 2 and seen.remembered == 1
        lay(world, 0, 0.1, -0.2, False)  # taken away from under it, and the robot drives off
        world.place_robot(0, -0.2, -0.25, math.pi)
        seen = frame()
        assert len(seen.seeds) == 2 and seen.remembered == 0  # the old place seen empty, the seed seen anew
    finally:
        camera.close()


def test_a_seed_just_set_down_under_the_arm_is_counted_by_its_lit_top():
    from experiments.studies.grip_creep import grip_a_seed

    world, sim = grip_a_seed(np.random.default_rng(0), 0.0, 0.0, 0.0)
    robot = sim.robots[0]
    tracker = vision.SeedTracker(world.half_side)
    camera = render.ArenaView(world, "top", size=(1280, 1280))
    try:
        assert seed_centres(world)[0, 2] > 0.02 and len(tracker.update(camera.render(), camera.camera()).seeds) == 0
        robot.set_arm_position(255)  # set it down, and let go: it stands under the arm
        sim.run(1.5)
        robot.set_fingers(False)
        sim.run(0.5)
        assert seed_centres(world)[0, 2] < 0.02
        image = camera.render()
        assert len(vision.measure(image, camera.camera(), world.half_side).seeds) == 0  # at a gripper: left out
        seen = tracker.update(image, camera.camera())
        assert len(seen.seeds) == 1
        assert np.hypot(seen.seeds[0].x - seed_centres(world)[0, 0], seen.seeds[0].y - seed_centres(world)[0, 1]) < 0.008
    finally:
        camera.close()


PLAN = vision.PlanScale(metres_per_pixel=0.001, centre_pixel=(400.0, 300.0))  # a photograph, 1 mm a pixel


def pixel(x, y):
    """Where ``PLAN`` shows the point (x, y) of the floor, as whole pixels."""
    u, v = PLAN.project(np.array([[x, y, 0.0]]))[0]
    return int(round(u)), int(round(v))


def held_up(image, x, fingers=True):
    """Draws into ``image`` a seed at (``x``, 0) at a gripper, its shaded side up, under an arm; with
    ``fingers``, the arm is raised and shows its fingers' faces along the seed."""
    import cv2

    cv2.rectangle(image, pixel(x + 0.006, 0.012), pixel(x + 0.010, -0.012), (40, 70, 160), -1)  # the arm's bar
    cv2.circle(image, pixel(x, 0.0), 8, (150, 110, 60), -1)  # the seed's shaded side
    if fingers:
        for side in (-1, 1):  # dark red, 3 mm wide, along the seed
            cv2.rectangle(image, pixel(x - 0.008, side * 0.009), pixel(x + 0.005, side * 0.012), (128, 26, 23), -1)


@pytest.mark.parametrize("known", [None, 1])
def test_a_tracker_told_the_number_of_seeds_drops_the_place_of_one_seen_carried(known):
    import cv2

    floor = np.full((600, 800, 3), 140, np.uint8)
    before = floor.copy()
    cv2.circle(before, pixel(0.0, 0.0), 8, (230, 180, 110), -1)  # a seed standing in the open, its top lit
    after = floor.copy()
    cv2.circle(after, pixel(0.0, 0.0), 28, (90, 90, 95), -1)  # a robot's body over where it lay
    held_up(after, 0.094)  # and a seed held up elsewhere
    tracker = vision.SeedTracker(half_side=0.29, seeds=known)
    assert len(tracker.update(before, PLAN).seeds) == 1
    seen = tracker.update(after, PLAN)
    assert seen.in_grippers == 1
    assert len(seen.seeds) == (1 if known is None else 0)  # remembered under the robot, unless that makes two


@pytest.mark.parametrize("seeds", [-1, 2.5, True])
def test_a_tracker_refuses_a_number_of_seeds_that_is_none(seeds):
    with pytest.raises(ValueError, match="seeds must be"):
        vision.SeedTracker(half_side=0.4, seeds=seeds)


def test_the_two_pieces_an_arm_leaves_of_a_seed_set_down_under_it_are_one_seed():
    import cv2

    image = np.full((600, 800, 3), 140, np.uint8)
    cv2.circle(image, (400, 300), 8, (230, 180, 110), -1)  # a standing seed, its top lit...
    image[270:330, 395:406] = (40, 70, 160)  # ...under an arm 11 mm wide: two slivers, each too small alone
    assert len(vision.measure(image, PLAN, half_side=0.29).seeds) == 0  # at a gripper: a picture alone leaves it
    seen = vision.SeedTracker(half_side=0.29).update(image, PLAN)
    assert len(seen.seeds) == 1
    assert abs(seen.seeds[0].x) < 0.002 and abs(seen.seeds[0].y) < 0.002


@pytest.mark.parametrize("raised", [True, False])
def test_a_shaded_seed_at_a_gripper_is_held_up_when_the_arm_is_raised_and_on_the_floor_when_not(raised):
    image = np.full((600, 800, 3), 140, np.uint8)
    held_up(image, 0.1, fingers=raised)  # never seen before: no place where it lay to go by
    [sighting] = vision.detect_seeds(image, PLAN, half_side=0.29)
    assert sighting.at_gripper and not sighting.top_lit and sighting.raised == raised
    assert len(vision.measure(image, PLAN, half_side=0.29).seeds) == 0  # a picture alone leaves it out
    seen = vision.SeedTracker(half_side=0.29).update(image, PLAN)
    assert len(seen.seeds) == (0 if raised else 1) and seen.in_grippers == (1 if raised else 0)
