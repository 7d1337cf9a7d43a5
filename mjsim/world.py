"""Build the experiment's world with MjSpec: a walled square arena, Kheperas and seeds at random places.

The robot and the seed come from ``models/khepera.xml`` and ``models/seed.xml``; every size used here for
placement is read from those files once they are compiled, so the MJCF stays the one source of geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mjsim import assets, portable
from mjsim.layout import (PLACEMENT_TRIES, ROBOT_CLEARANCE, SEED_CLEARANCE, Layout, WorldConfig,  # noqa: F401
                          WorldError, layout)

WALL_HEIGHT = 0.08  # m; not given in the paper: above any seed held up by the gripper (a choice)
WALL_CONTACT_BITS = 4  # contype and conaffinity of the walls: robot bodies and seeds collide, gripper pads do not
WALL_THICKNESS = 0.01

#: Surface kinds the IR model gives a reflectance to; ``World.geom_surface`` holds one per geom.
SURFACES = ("wall", "seed", "robot", "band", "floor")


@dataclass
class World:
    """A compiled world and what the rest of mjsim needs to find in it, by id."""

    config: WorldConfig
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    robot_prefixes: list[str]
    robot_body_ids: np.ndarray  # root body of each robot
    seed_body_ids: np.ndarray
    seed_geom_ids: np.ndarray
    geom_surface: list[str]  # surface kind of every geom, one of SURFACES
    geom_robot: np.ndarray  # index of the robot a geom belongs to, -1 for none
    seed_radius: float
    seed_height: float
    robot_radius: float
    half_side: float = field(init=False)
    initial_qpos: np.ndarray = field(init=False)
    initial_ctrl: np.ndarray = field(init=False)
    initial_act: np.ndarray = field(init=False)

    def __post_init__(self):
        self.half_side = self.config.arena / 2
        self.initial_qpos = self.data.qpos.copy()
        self.initial_ctrl = self.data.ctrl.copy()
        self.initial_act = self.data.act.copy()

    @property
    def n_robots(self) -> int:
        return len(self.robot_prefixes)

    def seed_positions(self) -> np.ndarray:
        """Positions (n, 3) of the seeds' frames (the middle of the bottom face when upright)."""
        return self.data.xpos[self.seed_body_ids].copy()

    def reset(self) -> None:
        """Back to the state right after building: same layout, everything at rest, time 0."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.initial_qpos
        self.data.ctrl[:] = self.initial_ctrl
        self.data.act[:] = self.initial_act
        mujoco.mj_forward(self.model, self.data)

    def place_robot(self, robot: int, x: float, y: float, heading: float) -> None:
        """Put a robot at rest at (x, y) facing ``heading`` (rad), arm and wheels as they are."""
        self._place(self.robot_body_ids[robot], x, y, heading)

    def place_seed(self, seed: int, x: float, y: float) -> None:
        """Stand a seed upright and at rest at (x, y)."""
        self._place(self.seed_body_ids[seed], x, y, 0.0)

    def _place(self, body: int, x: float, y: float, heading: float) -> None:
        joint = self.model.body_jntadr[body]
        qadr, vadr = self.model.jnt_qposadr[joint], self.model.jnt_dofadr[joint]
        self.data.qpos[qadr:qadr + 7] = [x, y, 0.0, *_quat_z(heading)]
        self.data.qvel[vadr:vadr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def robot_poses(self, frame=None) -> np.ndarray:
        """(n, 3): x, y and heading (rad) of every robot, in ``frame`` (anything with ``MjData``'s ``xpos``
        and ``xmat``: a frozen copy, say) or by default in the world's data as it is now."""
        frame = self.data if frame is None else frame
        xpos = frame.xpos[self.robot_body_ids]
        xmat = frame.xmat[self.robot_body_ids].reshape(-1, 3, 3)
        heading = portable.arctan2(xmat[:, 1, 0], xmat[:, 0, 0])
        return np.column_stack([xpos[:, 0], xpos[:, 1], heading])


@dataclass(frozen=True)
class HomePose:
    """The robot file's ``home`` keyframe (arm up, fingers open), by name: each joint's positions (the
    free joint left out: the world places each robot) and each actuator's target and activation."""

    qpos: dict[str, np.ndarray]
    ctrl: dict[str, float]
    act: dict[str, float]

    @classmethod
    def of(cls, robot: mujoco.MjModel) -> "HomePose":
        key = robot.key("home")
        qpos = {robot.joint(j).name: key.qpos[robot.jnt_qposadr[j]:robot.jnt_qposadr[j] + _joint_size(robot, j)]
                for j in range(robot.njnt) if robot.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE}
        ctrl = {robot.actuator(a).name: float(key.ctrl[a]) for a in range(robot.nu)}
        act = {robot.actuator(a).name: float(key.act[robot.actuator_actadr[a]]) for a in range(robot.nu)
               if robot.actuator_actadr[a] >= 0}
        return cls(qpos, ctrl, act)

    def put(self, model: mujoco.MjModel, data: mujoco.MjData, prefix: str) -> None:
        """Pose the robot of ``prefix`` in a world's ``data``."""
        for name, values in self.qpos.items():
            adr = model.joint(prefix + name).qposadr[0]
            data.qpos[adr:adr + len(values)] = values
        for name, value in self.ctrl.items():
            actuator = model.actuator(prefix + name).id
            data.ctrl[actuator] = value
            if name in self.act:
                data.act[model.actuator_actadr[actuator]] = self.act[name]


def _joint_size(model: mujoco.MjModel, joint: int) -> int:
    return {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}.get(model.jnt_type[joint], 1)


def _robot_spec() -> tuple[mujoco.MjSpec, mujoco.MjModel, HomePose]:
    """The robot as the world attaches it, compiled, and its home pose (read from its keyframe, which is then
    left out: a world has one start, not one keyframe per robot)."""
    spec = mujoco.MjSpec.from_file(str(assets.ROBOT_XML))
    # No rangefinder is computed by the physics. The IR sensors are cast by mjsim.ir (which skips the robot's
    # own parts and knows surfaces); the gripper's barrier is cast by mjsim.khepera when a controller reads
    # it, with mj_ray from the sensed state: the reading of the MJCF's sensor, bit for bit, which the physics
    # would cast at every step of every tick, read or not.
    for sensor in list(spec.sensors):
        if sensor.type == mujoco.mjtSensor.mjSENS_RANGEFINDER:
            spec.delete(sensor)
    compiled = spec.compile()
    for key in list(spec.keys):
        spec.delete(key)
    return spec, compiled, HomePose.of(compiled)


def _add_arena(spec: mujoco.MjSpec, side: float) -> None:
    world = spec.worldbody
    span = side / 2 + WALL_THICKNESS
    # Lights: one from straight above for the plan view, and a key light low from the west, whose soft shadows
    # fall across the photo view (the plan view leaves shadows off).
    world.add_light(name="overhead_light", pos=[0, 0, 2.0], dir=[0, 0, -1],
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.32, 0.32, 0.32], castshadow=False)
    key = np.array([0.85, -0.25, -1.0])  # from the west, a little north: shadows fall east, across the view
    world.add_light(name="key_light", pos=list(-key * 2.0), dir=list(key / np.linalg.norm(key)),
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.5, 0.48, 0.45],
                    specular=[0.15, 0.15, 0.15], castshadow=True, bulbradius=0.05)
    _add_cameras(world, side)
    # A plain, matte floor: a checker texture makes a photo frame dearer (llvmpipe samples it in every pass
    # over the floor's pixels), and a specular one shows the lights' highlight as rings.
    spec.add_material(name="floor", rgba=[0.54, 0.54, 0.51, 1], specular=0.0)
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[span, span, 0.05],
                   material="floor")
    # What the photo view sees around the arena: a table top and a room. Visual only (group 2: neither
    # contacts nor the IR rays see it).
    spec.add_texture(name="room", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.93, 0.93, 0.94],
                     rgb2=[0.55, 0.57, 0.6], width=256, height=256)
    spec.add_material(name="table", rgba=[0.42, 0.33, 0.25, 1], specular=0.1, shininess=0.2)
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[3 * side, 3 * side, 0.01],
                   pos=[0, 0, -0.0105], material="table", contype=0, conaffinity=0, group=2,
                   castshadow=False)  # beyond the key light's shadow map it would shade itself in dots
    half = side / 2 + WALL_THICKNESS / 2
    long = side / 2 + WALL_THICKNESS
    for name, pos, size in (
        ("wall_north", [0, half, WALL_HEIGHT / 2], [long, WALL_THICKNESS / 2, WALL_HEIGHT / 2]),
        ("wall_south", [0, -half, WALL_HEIGHT / 2], [long, WALL_THICKNESS / 2, WALL_HEIGHT / 2]),
        ("wall_east", [half, 0, WALL_HEIGHT / 2], [WALL_THICKNESS / 2, long, WALL_HEIGHT / 2]),
        ("wall_west", [-half, 0, WALL_HEIGHT / 2], [WALL_THICKNESS / 2, long, WALL_HEIGHT / 2]),
    ):
        world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos, size=size,
                       rgba=[0.93, 0.93, 0.91, 1], contype=WALL_CONTACT_BITS, conaffinity=WALL_CONTACT_BITS)


TOP_VIEW_FOVY = 12.0  # degrees: a narrow lens far away, nearly a map: an 8 cm wall hides 5 mm of floor
PHOTO_VIEW_FOVY = 38.0
PHOTO_VIEW_ELEVATION = 42.0  # degrees above the floor
PHOTO_VIEW_AZIMUTH = -112.0  # degrees from east: standing south of the arena, a little to the west
PHOTO_VIEW_DISTANCE = 1.75  # arena sides from the lens to the arena's centre


def _add_cameras(world, side: float) -> None:
    """``top_view``, straight down over the arena's centre, north up, framing the whole arena and its
    walls; ``photo_view``, the oblique view of a photographer standing beside the arena (the paper's
    figure 1)."""
    half = side / 2 + WALL_THICKNESS + 0.02
    height = half / math.tan(math.radians(TOP_VIEW_FOVY / 2)) + WALL_HEIGHT
    world.add_camera(name="top_view", pos=[0, 0, height], quat=[1, 0, 0, 0], fovy=TOP_VIEW_FOVY)
    target = np.array([0.0, 0.0, 0.0])
    elevation, azimuth = math.radians(PHOTO_VIEW_ELEVATION), math.radians(PHOTO_VIEW_AZIMUTH)
    distance = PHOTO_VIEW_DISTANCE * side  # the arena fills the frame's width
    eye = target + distance * np.array([math.cos(elevation) * math.cos(azimuth),
                                        math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
    world.add_camera(name="photo_view", pos=list(eye), quat=_look_at(eye, target), fovy=PHOTO_VIEW_FOVY)


def _look_at(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """The quaternion of a camera at ``eye`` looking at ``target`` with the world's z up in its image."""
    back = (eye - target) / np.linalg.norm(eye - target)  # a camera looks along its -z
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, up, back]).reshape(-1))
    return list(quat)


def _quat_z(angle: float) -> list[float]:
    return [math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)]


def _seed_size(seed_spec: mujoco.MjSpec) -> tuple[float, float]:
    """The seed's radius and half height, from the compiled MJCF."""
    radius, half_height = (float(v) for v in seed_spec.compile().geom("seed").size[:2])
    return radius, half_height


def build_world(config: WorldConfig, rng: np.random.Generator | None = None) -> World:
    """Build and compile the world ``config`` asks for.

    Args:
      config: arena side, numbers of robots and seeds, random seed and physics timestep.
      rng: the run's random generator; made from ``config.seed`` when not given. Placement draws
        from it (``layout``), so the same generator state gives the same world.

    Raises:
      WorldError: for a request that cannot be met (no robot, negative counts, no room, tiny arena).
    """
    config.check()
    rng = np.random.default_rng(config.seed) if rng is None else rng

    robot_spec, robot, home = _robot_spec()
    seed_spec = mujoco.MjSpec.from_file(str(assets.SEED_XML))
    robot_radius = float(robot.geom("body").size[0])
    seed_radius, seed_half_height = _seed_size(seed_spec)

    spec = mujoco.MjSpec()
    spec.copy_during_attach = True  # the robot and seed specs are attached many times
    spec.modelname = "khepera_arena"
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.integrator = robot_spec.option.integrator
    spec.option.cone = robot_spec.option.cone
    spec.option.impratio = robot_spec.option.impratio
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 1280
    # The photo view's shadows (the plan view turns them off): the key light's shadow map spans +/- 0.6 of the
    # arena's side across the light, the arena and its walls' shadows with little to spare, so 512 texels
    # draw them as finely as 1024 over the default span (+/- the side), and for less. Every light is
    # directional, so a cylinder's sides light the same whatever their stacks: two stacks cost less.
    spec.visual.quality.shadowsize = 512
    spec.visual.map.shadowclip = 0.6
    spec.visual.quality.numstacks = 2
    spec.visual.quality.offsamples = 0
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.15, 0.15, 0.15]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.stat.extent = config.arena
    spec.stat.center = [0, 0, 0]
    _add_arena(spec, config.arena)

    start = layout(config, rng, seed_radius)
    prefixes = []
    for i, (x, y, heading) in enumerate(start.robots):
        frame = spec.worldbody.add_frame(pos=[x, y, 0.0], quat=_quat_z(heading))
        prefix = f"robot{i}/"
        spec.attach(robot_spec, prefix=prefix, frame=frame)
        prefixes.append(prefix)
    for i, (x, y, heading) in enumerate(start.seeds):
        frame = spec.worldbody.add_frame(pos=[x, y, 0.0], quat=_quat_z(heading))
        spec.attach(seed_spec, prefix=f"seed{i}/", frame=frame)
    for i in range(config.seeds):
        spec.body(f"seed{i}/seed").sleep = mujoco.mjtSleepPolicy.mjSLEEP_INIT

    model = spec.compile()
    data = mujoco.MjData(model)
    for prefix in prefixes:
        home.put(model, data, prefix)  # as a Khepera starts an experiment
    mujoco.mj_forward(model, data)

    robot_body_ids = np.array([model.body(p + "khepera").id for p in prefixes], dtype=int)
    seed_body_ids = np.array([model.body(f"seed{i}/seed").id for i in range(config.seeds)], dtype=int)
    seed_geom_ids = np.array([model.geom(f"seed{i}/seed").id for i in range(config.seeds)], dtype=int)
    geom_surface, geom_robot = _classify_geoms(model, robot_body_ids, set(seed_body_ids.tolist()))
    return World(config=config, spec=spec, model=model, data=data, robot_prefixes=prefixes,
                 robot_body_ids=robot_body_ids, seed_body_ids=seed_body_ids,
                 seed_geom_ids=seed_geom_ids, geom_surface=geom_surface,
                 geom_robot=geom_robot, seed_radius=seed_radius, seed_height=2 * seed_half_height,
                 robot_radius=robot_radius)


def _classify_geoms(model: mujoco.MjModel, robot_body_ids: np.ndarray, seed_body_ids: set[int]):
    root_to_robot = {int(b): i for i, b in enumerate(robot_body_ids)}
    surface, owner = [], np.full(model.ngeom, -1, dtype=int)
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        robot = root_to_robot.get(int(model.body_rootid[body]), -1)
        owner[g] = robot
        name = model.geom(g).name
        if robot >= 0:
            surface.append("band" if name.endswith("reflecting_band") else "robot")
        elif body in seed_body_ids:
            surface.append("seed")
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            surface.append("floor")
        else:
            surface.append("wall")
    return surface, owner
