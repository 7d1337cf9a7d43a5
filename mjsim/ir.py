"""The Khepera's infrared proximity sensors: ray lobes, a response fitted to the real robot, noise.

Each sensor is a camera in ``khepera.xml``; one ray per pixel of its ``resolution`` inside its ``fovy``
makes the sensor's lobe. A ray that hits a surface at distance r (mm) with incidence cosine c adds

    w * reflectance * c / (r + offset)^2

to the sensor's irradiance E, where w is a Gaussian weight of the ray's angle off the sensor axis, scaled
so that a flat white wall square to the axis at distance d gives E = 1 / (d + offset)^2 at long range.
The reading is ``clip(scale * (gain * E - threshold) + noise, 0, 1023)``: the threshold makes the
sharp fall to zero the real sensors show at 31 to 37 mm, the clip their saturation below about 17 mm.
``scale``, ``threshold`` and ``offset`` are fitted to the median of the measured best readings in
``mjsim/data/khepera_wall_response.csv`` for the lobe the model actually has; the spread of the
per-sensor gains is fitted from the same table. An ``IRModel`` holds all of it; one fitted to a user's own
robot (``khepera calibrate ir --fit``) is a JSON file an experiment names (``ir = "..."``).

Rays skip the robot's own parts (its body and band, wheels, arm, fingers) and visual meshes, and try only
geoms whose bounding sphere comes within ``MAX_RANGE`` of the sensor. They are cast by ``mjsim.raycast``,
all sensors of all robots in one call.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from mjsim import assets, portable, raycast
from mjsim.world import SURFACES

N_SENSORS = 8
MAX_COUNT = 1023
MAX_RANGE = 0.15  # m; beyond it even the reflecting band stays under the threshold
#: Geom groups the rays see: 0 and 1 for the world and seeds, 3 for the robots' collision geoms.
RAY_GROUPS = np.array([1, 1, 0, 1, 0, 0], dtype=np.uint8)
FIT_RANGE_MM = (17.0, 37.0)


@dataclass(frozen=True)
class IRParameters:
    """What the IR model takes beyond the fitted response. Every figure is a documented choice."""

    lobe_sigma_deg: float = 25.0  # Gaussian width of the lobe's weights
    noise_sd: float = 5.5  # counts; with the clip at 0 this gives mean about 2, sd about 3, half zeros
    reflectance: dict = field(default_factory=lambda: {
        "wall": 1.0,  # the measured response is against a white wall: the reference surface
        "seed": 1.0,  # light, like the white reference wall
        "robot": 0.3,  # dark plastic and circuit boards
        "band": 25.0,  # the reflecting band: a robot at 45 mm reads like a wall at 25 mm (4-5 cm, the paper)
        "floor": 0.3,
    })


@dataclass(frozen=True)
class Lobe:
    """Ray directions of one sensor in its camera frame (camera looks along -z) and their weights."""

    directions: np.ndarray  # (n, 3), unit vectors
    weights: np.ndarray  # (n,)

    @property
    def cos_off_axis(self) -> np.ndarray:
        return -self.directions[:, 2]

    @classmethod
    def from_camera(cls, model: mujoco.MjModel, camera_id: int, sigma_deg: float) -> "Lobe":
        width, height = (int(v) for v in model.cam_resolution[camera_id])
        if width < 1 or height < 1:
            raise ValueError(f"camera {model.camera(camera_id).name} has no resolution for its IR lobe")
        half_h = math.tan(math.radians(model.cam_fovy[camera_id]) / 2)
        half_w = half_h * width / height
        u = ((np.arange(width) + 0.5) / width * 2 - 1) * half_w
        v = ((np.arange(height) + 0.5) / height * 2 - 1) * half_h
        uu, vv = np.meshgrid(u, v)
        dirs = np.column_stack([uu.ravel(), vv.ravel(), -np.ones(uu.size)])
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        cosine = np.clip(-dirs[:, 2], -1, 1)
        weights = portable.exp(-0.5 * (portable.arccos(cosine) / math.radians(sigma_deg)) ** 2)
        weights /= np.sum(weights * (cosine * cosine * cosine))
        return cls(directions=dirs, weights=weights)

    def flat_wall_irradiance(self, distance_mm: np.ndarray, offset_mm: float) -> np.ndarray:
        """Irradiance from a white wall square to the axis at each distance (mm)."""
        c = self.cos_off_axis[None, :]
        r = np.asarray(distance_mm, float)[:, None] / c
        return np.sum(self.weights * c / np.maximum(r + offset_mm, 1.0) ** 2, axis=1)


def read_wall_table(path: Path = assets.WALL_RESPONSE_CSV) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The measured table: distances (mm), best readings (n, 8) and nominal-heading readings (n, 8)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    table = np.array(rows[1:], dtype=float)
    return table[:, 0], table[:, 1:9], table[:, 9:17]


@dataclass(frozen=True)
class WallResponse:
    """Reading = clip(scale * (gain * E - threshold), 0, 1023), with E from ``Lobe`` (computed for every
    sensor by ``mjsim.raycast.read``)."""

    scale: float
    threshold: float
    offset_mm: float
    gain_log_sd: float
    rms_error: float  # counts, against the measured median over the fit range

    @classmethod
    def fit(cls, lobe: Lobe, path: Path = assets.WALL_RESPONSE_CSV) -> "WallResponse":
        """Least-squares fit to the median over sensors of the best readings, 17 to 37 mm."""
        distance, best, _ = read_wall_table(path)
        keep = (distance >= FIT_RANGE_MM[0]) & (distance <= FIT_RANGE_MM[1])
        d, target = distance[keep], np.median(best[keep], axis=1)
        unsaturated = target < MAX_COUNT
        fitted = None
        for offset in np.arange(-8.0, 12.01, 0.25):
            e = lobe.flat_wall_irradiance(d, offset)
            thresholds = np.linspace(0.2, 1.5, 131) * e.min()  # about E at the far end
            # each threshold's least-squares scale over the unsaturated readings, then its error over all; plain
            # sums in order, not BLAS dot products, whose kernel (and so their last bits) varies by CPU
            x = e[unsaturated][None, :] - thresholds[:, None]
            scales = np.array([_dot(row, target[unsaturated]) / _dot(row, row) for row in x])
            predicted = np.clip(scales[:, None] * (e[None, :] - thresholds[:, None]), 0, MAX_COUNT)
            errors = np.where(scales > 0, np.sqrt(np.mean((predicted - target) ** 2, axis=1)), np.inf)
            i = int(np.argmin(errors))  # the first of equal errors, as a scan in order keeps it
            if np.isfinite(errors[i]) and (fitted is None or errors[i] < fitted[0]):
                fitted = (errors[i], float(scales[i]), thresholds[i], offset)
        error, scale, threshold, offset = fitted
        e = lobe.flat_wall_irradiance(d, offset)
        gains = portable.exp(np.linspace(-2.5, 2.5, 501))
        log_gains = []
        for s in range(N_SENSORS):
            predicted = np.clip(scale * (gains[:, None] * e[None, :] - threshold), 0, MAX_COUNT)
            log_gains.append(math.log(gains[np.argmin(np.sum((predicted - best[keep, s]) ** 2, axis=1))]))
        return cls(scale=scale, threshold=threshold, offset_mm=float(offset),
                   gain_log_sd=float(np.std(log_gains)), rms_error=float(error))


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return sum(float(x) * float(y) for x, y in zip(a, b))


@dataclass(frozen=True)
class IRModel:
    """Everything the IR sensors' readings are made of: the lobe, noise and reflectances (``parameters``)
    and the response (``response``; None: fitted to the real Khepera's measured wall table for the lobe)."""

    parameters: IRParameters = field(default_factory=IRParameters)
    response: WallResponse | None = None

    FORMAT = "khepera-ir-model"

    def to_dict(self, **more) -> dict:
        """The model as a JSON file holds it; ``more`` (the fit's residuals, say) goes beside."""
        return {"format": self.FORMAT, "parameters": dataclasses.asdict(self.parameters),
                "response": None if self.response is None else dataclasses.asdict(self.response), **more}

    @classmethod
    def from_dict(cls, content) -> "IRModel":
        """The model ``to_dict`` wrote.

        Raises:
          ValueError: for content that is not such a model, in one sentence.
        """
        if not isinstance(content, dict) or content.get("format") != cls.FORMAT:
            raise ValueError(f"not an IR model: it has no \"format\": \"{cls.FORMAT}\"")
        parameters = _fields_of(IRParameters, content.get("parameters", {}), "parameters")
        reflectance = parameters.get("reflectance", IRParameters().reflectance)
        if not isinstance(reflectance, dict) or set(reflectance) != set(SURFACES) or not all(
                _number(v) and v >= 0 for v in reflectance.values()):
            raise ValueError(f"its reflectance must give each of {', '.join(SURFACES)} a number of at least 0")
        parameters["reflectance"] = {k: float(v) for k, v in reflectance.items()}
        for name, least in (("lobe_sigma_deg", 1e-9), ("noise_sd", 0.0)):
            if name in parameters and not (_number(parameters[name]) and parameters[name] >= least):
                raise ValueError(f"its {name} must be a number of at least {least:g}, not {parameters[name]!r}")
        response = content.get("response")
        if response is not None:
            response = _fields_of(WallResponse, response, "response")
            for name in ("scale", "threshold", "offset_mm", "gain_log_sd", "rms_error"):
                if (name != "rms_error" or name in response) and not _number(response.get(name)):
                    raise ValueError(f"its response needs a number {name}")
            if response["scale"] <= 0 or response["gain_log_sd"] < 0:
                raise ValueError("its response needs a positive scale and a gain_log_sd of at least 0")
            response = WallResponse(**{"rms_error": float("nan"), **{k: float(v) for k, v in response.items()}})
        return cls(IRParameters(**parameters), response)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _fields_of(cls, content, name: str) -> dict:
    if not isinstance(content, dict):
        raise ValueError(f"its {name} must be a table")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(content) - known)
    if unknown:
        raise ValueError(f"its {name} have an unknown field '{unknown[0]}'")
    return dict(content)


class IRSensors:
    """The 8 IR sensors of every robot in a world, read all at once at the robot's sensing rate.

    Args:
      world: the built world.
      rng: the run's generator, for the per-sensor gains (drawn here) and the noise (at each read).
      ir: lobe width, noise, reflectances and response.
      nominal: gain 1 for every sensor and no noise, for calibration against the measured curve.
    """

    def __init__(self, world, rng: np.random.Generator, ir: IRModel = IRModel(), nominal: bool = False):
        self.world = world
        self.rng = rng
        self.params = params = ir.parameters
        self.nominal = nominal
        model = world.model
        self._cams = np.array([[model.camera(f"{p}ir_{k}").id for k in range(N_SENSORS)]
                               for p in world.robot_prefixes], dtype=int)
        self.lobes = [Lobe.from_camera(model, int(c), params.lobe_sigma_deg) for c in self._cams[0]]
        self.response = ir.response or WallResponse.fit(self.lobes[2])
        n = world.n_robots
        self.gains = (np.ones((n, N_SENSORS)) if nominal
                      else portable.exp(rng.normal(0.0, self.response.gain_log_sd, size=(n, N_SENSORS))))
        unknown = set(world.geom_surface) - set(params.reflectance)
        if unknown:
            raise ValueError(f"no reflectance for surfaces {sorted(unknown)}")
        self._reflectance = np.array([params.reflectance[s] for s in world.geom_surface])
        sizes = {len(lobe.weights) for lobe in self.lobes}
        if len(sizes) != 1:
            raise ValueError("every IR camera must have the same resolution")
        nray = sizes.pop()
        self._geoms = _ray_visible_geoms(model)
        self._geom_args = (self._geoms, model.geom_type[self._geoms].astype(np.int64),
                           model.geom_size[self._geoms], model.geom_rbound[self._geoms],
                           world.geom_robot[self._geoms].astype(np.int64))
        self._sensor_robot = np.repeat(np.arange(n), N_SENSORS).astype(np.int64)
        shape = (n * N_SENSORS, nray)
        self.hit_geom = np.zeros(shape, dtype=np.int64)
        self.hit_distance = np.zeros(shape)
        self.hit_cosine = np.zeros(shape)
        self.hit_direction = np.zeros(shape + (3,))
        self._sensor_cams = self._cams.reshape(-1).astype(np.int64)
        self._sensor_local_dirs = np.stack([lobe.directions for lobe in self.lobes] * n)  # (n * 8, nray, 3)
        self._sensor_weights = np.stack([lobe.weights for lobe in self.lobes] * n)  # (n * 8, nray)
        self._irradiance = np.zeros(n * N_SENSORS)
        self._gains = self.gains.reshape(-1).copy()
        self._no_noise = np.zeros(0)
        self._counts = np.zeros(n * N_SENSORS, dtype=np.int64)

    def cast(self, frame=None) -> None:
        """Cast every sensor's rays from the world's poses in ``frame``.

        ``frame`` is anything with the arrays ``cam_xpos``, ``cam_xmat``, ``geom_xpos`` and ``geom_xmat`` of
        the world's ``MjData`` (a frozen copy, say); by default the world's data as it is now.
        The rays' world directions land in ``hit_direction`` (n_robots * 8, rays, 3) and their nearest
        hits in ``hit_geom``, ``hit_distance`` (m) and ``hit_cosine`` (n_robots * 8, rays); sensor k of
        robot r is row 8 r + k.
        """
        frame = self.world.data if frame is None else frame
        raycast.cast(self._sensor_cams, frame.cam_xpos, frame.cam_xmat, self._sensor_local_dirs,
                     self._sensor_robot, *self._geom_args, frame.geom_xpos, frame.geom_xmat, MAX_RANGE,
                     self.hit_direction, self.hit_geom, self.hit_distance, self.hit_cosine)

    def read(self, frame=None) -> np.ndarray:
        """Counts (n_robots, 8) as the real sensors would report them in ``frame`` (see ``cast``):
        integers 0..1023."""
        frame = self.world.data if frame is None else frame
        noise = self._no_noise if self.nominal else self.rng.normal(0.0, self.params.noise_sd,
                                                                     size=self._irradiance.shape)
        raycast.read(self._sensor_cams, frame.cam_xpos, frame.cam_xmat, self._sensor_local_dirs,
                     self._sensor_robot, *self._geom_args, frame.geom_xpos, frame.geom_xmat, MAX_RANGE,
                     self.hit_direction, self.hit_geom, self.hit_distance, self.hit_cosine, self._sensor_weights,
                     self._reflectance, self.response.offset_mm, self._irradiance, self._gains,
                     self.response.scale, self.response.threshold, noise, self._counts)
        return self._counts.reshape(self._cams.shape).copy()


def _ray_visible_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the geoms the IR rays see: planes, and geoms of the groups in ``RAY_GROUPS`` not made invisible.

    Raises:
      ValueError: for a visible geom of a type the caster does not handle (a mesh, say).
    """
    visible = []
    for g in range(model.ngeom):
        kind = int(model.geom_type[g])
        group = min(int(model.geom_group[g]), len(RAY_GROUPS) - 1)
        mat = int(model.geom_matid[g])
        alpha = model.mat_rgba[mat][3] if mat >= 0 else model.geom_rgba[g][3]
        if (kind != raycast.PLANE and not RAY_GROUPS[group]) or alpha == 0:
            continue
        if kind not in raycast.SUPPORTED:
            raise ValueError(f"the IR rays see geom {model.geom(g).name or g} (group {group}), a "
                             f"{mujoco.mjtGeom(kind).name[7:].lower()}; they handle only "
                             f"{', '.join(raycast.SUPPORTED.values())} geoms (move it to group 2 to hide it)")
        visible.append(g)
    return np.array(visible, dtype=np.int64)
