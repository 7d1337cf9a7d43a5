"""The IR calibration studies: the model's readings against distance and heading for a wall, a seed or a
robot (``run``), and the model fitted to a robot's own readings (``fit``).

``run`` writes ``ir_response.csv`` (target, distance_mm, heading_deg, sensor, reading, reading_sd),
``ir_response.png`` (per sensor, the best reading over headings against distance, with the measured
real-Khepera curves drawn over it), ``ir_lobes.png`` (polar lobe plots like the paper's figure 3)
and ``ir_calibration.json`` (the fitted response and the model's parameters).

``fit`` takes a table with the columns of ``ir_response.csv``, measured on one's own robot on the same
bench (the distance from the body to the target, the robot's heading to it), and fits the response, the
lobe's width and the sensors' gains to it: ``ir_model.json`` is an ``mjsim.ir.IRModel`` that an experiment
names (``ir = "ir_model.json"``) to run with that robot's sensors.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from experiments import plotting
from experiments.errors import UserError
from experiments.records import read_csv, write_json
from experiments.records import write_csv as write_table
from mjsim.ir import MAX_COUNT, N_SENSORS, IRModel, IRParameters, WallResponse, read_wall_table
from mjsim.ir_bench import TARGETS, IRBench

COLUMNS = ["target", "distance_mm", "heading_deg", "sensor", "reading", "reading_sd"]


def measure(target: str, distances, headings, samples: int, rng: np.random.Generator,
            nominal: bool = False, progress: bool = True, ir: IRModel = IRModel()) -> tuple[np.ndarray, IRBench]:
    """Mean and sd of ``samples`` readings: an array (distances, headings, 8, 2), and the bench."""
    bench = IRBench(target, rng, nominal=nominal, ir=ir)
    out = np.zeros((len(distances), len(headings), N_SENSORS, 2))
    cells = [(i, j) for i in range(len(distances)) for j in range(len(headings))]
    for i, j in tqdm(cells, desc=f"IR {target}", unit="pose", disable=not progress, leave=False):
        bench.place(distances[i], headings[j])
        readings = bench.read(samples)
        out[i, j, :, 0] = readings.mean(axis=0)
        out[i, j, :, 1] = readings.std(axis=0)
    return out, bench


def write_csv(path: Path, target: str, distances, headings, result: np.ndarray) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for i, d in enumerate(distances):
            for j, h in enumerate(headings):
                for k in range(N_SENSORS):
                    writer.writerow([target, f"{d:g}", f"{h:g}", k, f"{result[i, j, k, 0]:.2f}",
                                     f"{result[i, j, k, 1]:.2f}"])


def _sensor_panels(draw, ylabel: str):
    """A figure of 8 panels, one per sensor, each drawn by ``draw(ax, sensor)`` over readings 0 to 1023."""
    plt = plotting.pyplot()
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5), sharex=True, sharey=True)
    for k, ax in enumerate(axes.ravel()):
        draw(ax, k)
        ax.set_ylim(-20, 1060)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("distance from the body (mm)")
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    return plt, fig


def plot_response(path: Path, target: str, distances, result: np.ndarray) -> None:
    measured_d, measured_best, _ = read_wall_table()
    median = np.median(measured_best, axis=1)
    best = result[..., 0].max(axis=1)  # best over headings, (distances, 8)

    def draw(ax, k):
        ax.plot(distances, best[:, k], "o-", ms=3, color="C0", label=f"simulated ({target})")
        ax.plot(measured_d, measured_best[:, k], "s--", ms=3, color="C3", label="real sensor, wall")
        ax.plot(measured_d, median, ":", color="k", label="real median, wall")
        ax.set_title(f"sensor {k}")

    plt, fig = _sensor_panels(draw, "reading (best over headings)")
    fig.suptitle(f"IR response against distance: {target} (simulated) and a wall (real Khepera)")
    fig.tight_layout()
    plotting.save(fig, path, dpi=110)
    plt.close(fig)


def plot_lobes(path: Path, target: str, distances, headings, result: np.ndarray) -> None:
    """Polar maps of the reading around the robot: direction of the target in the robot frame, distance."""
    plt = plotting.pyplot()
    direction = np.radians(-np.asarray(headings, float))  # the target's bearing seen from the robot
    order = np.argsort(direction)
    theta, radius = np.meshgrid(direction[order], np.asarray(distances, float))
    fig = plt.figure(figsize=(15, 8))
    panels = [("all sensors (max)", result[..., 0].max(axis=2))]
    panels += [(f"sensor {k}", result[:, :, k, 0]) for k in range(N_SENSORS)]
    for n, (title, value) in enumerate(panels):
        ax = fig.add_subplot(2, 5, n + 1 if n == 0 else n + 2, projection="polar")
        mesh = ax.pcolormesh(theta, radius, value[:, order], cmap="Greys", vmin=0, vmax=1023, shading="auto")
        ax.set_title(title, fontsize=9)
        ax.set_ylim(0, max(distances))
        ax.tick_params(labelsize=6)
    fig.colorbar(mesh, ax=fig.axes, shrink=0.6, label="reading (dark = saturated)")
    fig.suptitle(f"Detection lobes, target: {target} (bearing of the target around the robot, distance in mm)")
    plotting.save(fig, path, dpi=110)
    plt.close(fig)


def run(target: str, distances, headings, samples: int, out: Path, seed: int, nominal: bool,
        progress: bool = True) -> dict:
    """Run the study and write its files into ``out``; returns a short summary."""
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    result, bench = measure(target, distances, headings, samples, rng, nominal, progress)
    write_csv(out / "ir_response.csv", target, distances, headings, result)
    plot_response(out / "ir_response.png", target, distances, result)
    plot_lobes(out / "ir_lobes.png", target, distances, headings, result)
    ir = bench.sim.ir
    summary = {
        "target": target, "samples": samples, "seed": seed, "nominal": nominal,
        "fitted_response": dataclasses.asdict(ir.response),
        "parameters": dataclasses.asdict(ir.params),
        "gains": ir.gains[0].round(4).tolist(),
        "lobe_rays": len(ir.lobes[0].weights),
    }
    if target == "wall":
        summary["rms_vs_measured_median"] = _rms_against_median(distances, result)
    (out / "ir_calibration.json").write_text(json.dumps(summary, indent=2))
    return summary


def _rms_against_median(distances, result) -> float | None:
    """RMS (counts) of the median over sensors of the best simulated readings against the measured one."""
    measured_d, measured_best, _ = read_wall_table()
    median = dict(zip(measured_d, np.median(measured_best, axis=1)))
    simulated = np.median(result[..., 0].max(axis=1), axis=1)
    pairs = [(s, median[d]) for d, s in zip(distances, simulated) if d in median and 17 <= d <= 37]
    if not pairs:
        return None
    s, m = np.array(pairs).T
    return float(np.sqrt(np.mean((s - m) ** 2)))


# Fitting the IR model to a robot's own readings ---------------------------------------------------------
FIT_COLUMNS = ["target", "distance_mm", "heading_deg", "sensor", "reading"]
FIT_READINGS = (20.0, 1000.0)  # readings between these (counts) fix the response; the others only bound it
SIGMA_GRID = np.arange(5.0, 60.01, 1.0)  # degrees, the lobe width's coarse search
OFFSET_GRID = np.arange(-10.0, 15.01, 0.5)  # mm, the response offset's coarse search


@dataclass(frozen=True)
class Readings:
    """A robot's own IR readings: one row per target, distance (mm), heading (deg), sensor and mean reading,
    with its standard deviation where the table gives one (nan otherwise)."""

    target: np.ndarray
    distance_mm: np.ndarray
    heading_deg: np.ndarray
    sensor: np.ndarray
    reading: np.ndarray
    reading_sd: np.ndarray

    @classmethod
    def read(cls, path: Path) -> "Readings":
        """The table at ``path``, with the columns of ``ir_response.csv`` (``reading_sd`` optional).

        Raises:
          UserError: for a missing or damaged table, or values out of their range, naming the file.
        """
        header, rows = read_csv(path)
        missing = [c for c in FIT_COLUMNS if c not in header]
        if missing:
            raise UserError(f"{path} has no column '{missing[0]}'; it needs {', '.join(FIT_COLUMNS)} "
                            f"(and reading_sd, optionally)")
        if not rows:
            raise UserError(f"{path} holds no readings")
        column = {name: [row[header.index(name)] for row in rows] for name in header}
        targets = np.array(column["target"])
        bad = sorted(set(targets) - set(TARGETS))
        if bad:
            raise UserError(f"{path}: target '{bad[0]}' is none of {', '.join(TARGETS)}")

        def numbers(name, low, high, whole=False):
            try:
                values = np.array([float(v) for v in column[name]])
            except ValueError:
                raise UserError(f"{path}: its column {name} holds something that is not a number")
            wrong = ~np.isfinite(values) | (values < low) | (values > high)
            if whole:
                wrong |= values != np.round(values)
            if wrong.any():
                line = int(np.flatnonzero(wrong)[0]) + 2
                raise UserError(f"{path}, line {line}: {name} {column[name][line - 2]} is not "
                                f"{'a whole number ' if whole else 'a number '}from {low:g} to {high:g}")
            return values

        sd = numbers("reading_sd", 0, MAX_COUNT) if "reading_sd" in header else np.full(len(rows), np.nan)
        return cls(targets, numbers("distance_mm", 0, 150), numbers("heading_deg", -360, 360),
                   numbers("sensor", 0, N_SENSORS - 1, whole=True).astype(int), numbers("reading", 0, MAX_COUNT), sd)


@dataclass(frozen=True)
class IRFit:
    """The IR model fitted to ``Readings``, its per-sensor gains and what it predicts for each row."""

    model: IRModel
    gains: np.ndarray  # (8,), geometric mean 1 over the sensors fitted
    fitted: list[int]  # the sensors with readings enough to fit their gain; the others' is 1
    predicted: np.ndarray  # (rows,)
    rms_error: float
    rms_by_sensor: list[float]


def _pose_rays(readings: Readings) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rays of every distinct pose of ``readings`` cast once on the IR bench: their distances (mm) and
    their cosines times the reflectances met (poses, 8, rays), each row's pose, and the rays' angles off
    their sensor's axis (8, rays)."""
    poses = sorted(set(zip(readings.target, readings.distance_mm, readings.heading_deg)))
    index = {pose: i for i, pose in enumerate(poses)}
    distance, cosine, reflectance = [], [], []
    benches = {}
    for target, d, h in poses:
        bench = benches.get(target) or benches.setdefault(target, IRBench(target, np.random.default_rng(0),
                                                                           nominal=True))
        bench.place(float(d), float(h))
        hit_distance, hit_cosine, hit_reflectance = bench.rays()
        distance.append(hit_distance * 1000.0)
        cosine.append(hit_cosine)
        reflectance.append(hit_reflectance)
    lobes = next(iter(benches.values())).sim.ir.lobes
    off_axis = np.array([np.arccos(np.clip(lobe.cos_off_axis, -1, 1)) for lobe in lobes])
    rows = np.array([index[p] for p in zip(readings.target, readings.distance_mm, readings.heading_deg)])
    return np.stack(distance), np.stack(cosine) * np.stack(reflectance), rows, off_axis


def _lobe_weights(off_axis: np.ndarray, sigma_deg: float) -> np.ndarray:
    """The rays' weights as ``mjsim.ir.Lobe`` makes them: a Gaussian of the angle, normalised so that a wall
    square to the axis reads 1 / (d + offset)^2 far away."""
    weights = np.exp(-0.5 * (off_axis / np.radians(sigma_deg)) ** 2)
    return weights / np.sum(weights * np.cos(off_axis) ** 3, axis=1, keepdims=True)


def fit_ir_model(readings: Readings, parameters: IRParameters = IRParameters()) -> IRFit:
    """Fit the IR response (scale, threshold, offset), the lobe's width and each sensor's gain to a robot's
    own readings, by least squares over the readings between ``FIT_READINGS``; the noise from their
    ``reading_sd`` where given. Reflectances stay ``parameters``'.

    For a lobe width and an offset the irradiance of every row is fixed, and the reading is linear in the
    rest (gain x scale per sensor, and scale x threshold): so those come from a linear least squares, and
    the width and the offset from a search over a grid, refined around its best.

    Raises:
      UserError: when some sensor has fewer than two readings to fit.
    """
    distance, weight, rows, off_axis = _pose_rays(readings)
    sensors = readings.sensor
    useful = (readings.reading > FIT_READINGS[0]) & (readings.reading < FIT_READINGS[1])
    fitted = [k for k in range(N_SENSORS) if np.count_nonzero(useful & (sensors == k)) >= 2]
    if not fitted:
        raise UserError(f"No sensor has two readings between {FIT_READINGS[0]:g} and {FIT_READINGS[1]:g} counts; "
                        f"the fit needs readings where the response is neither dark nor saturated")
    useful &= np.isin(sensors, fitted)  # a sensor that never sees the target keeps the others' mean gain

    def solve(sigma: float, offset: float):
        reach = weight / np.maximum(distance + offset, 1.0) ** 2  # (poses, 8, rays); no hit: weight 0
        e = np.einsum("psr,sr->ps", reach, _lobe_weights(off_axis, sigma))[rows, sensors]
        x = np.zeros((len(e), N_SENSORS + 1))
        x[np.arange(len(e)), sensors] = e
        x[:, -1] = -1.0
        solution = np.linalg.lstsq(x[useful], readings.reading[useful], rcond=None)[0]
        slopes = solution[:N_SENSORS]
        slopes[[k for k in range(N_SENSORS) if k not in fitted]] = np.exp(np.mean(np.log(np.abs(slopes[fitted]))))
        predicted = np.clip(x @ solution, 0.0, MAX_COUNT)
        return float(np.sqrt(np.mean((predicted - readings.reading) ** 2))), solution, predicted

    _, sigma, offset = min(((solve(s, o)[0], s, o) for s in SIGMA_GRID for o in OFFSET_GRID), key=lambda t: t[0])
    _, sigma, offset = min(((solve(s, o)[0], s, o) for s in np.arange(sigma - 1.0, sigma + 1.001, 0.05)
                            for o in np.arange(offset - 0.5, offset + 0.501, 0.025) if s > 1.0),
                           key=lambda t: t[0])
    rms, solution, predicted = solve(sigma, offset)
    slopes, intercept = solution[:N_SENSORS], solution[-1]
    if np.any(slopes[fitted] <= 0):
        raise UserError("The readings do not rise as the target comes closer; the fit found a sensor with a "
                        "negative gain")
    scale = float(np.exp(np.mean(np.log(slopes[fitted]))))
    gains = slopes / scale
    clear = np.isfinite(readings.reading_sd) & useful  # where the noise is neither clipped nor saturated
    noise = float(np.sqrt(np.mean(readings.reading_sd[clear] ** 2))) if clear.any() else parameters.noise_sd
    response = WallResponse(scale=scale, threshold=float(intercept / scale), offset_mm=float(offset),
                            gain_log_sd=float(np.std(np.log(gains[fitted]))), rms_error=rms)
    model = IRModel(dataclasses.replace(parameters, lobe_sigma_deg=float(sigma), noise_sd=noise), response)
    by_sensor = [float(np.sqrt(np.mean((predicted - readings.reading)[sensors == k] ** 2)))
                 if np.any(sensors == k) else float("nan") for k in range(N_SENSORS)]
    return IRFit(model, gains, fitted, predicted, rms, by_sensor)


def fit(data: Path, out: Path, progress: bool = False) -> dict:
    """Fit an IR model to the readings in ``data`` and write into ``out``: ``ir_model.json`` (the model an
    experiment names with ``ir = ...``, with the fit's residuals), ``ir_fit_residuals.csv`` (each reading,
    the fit's and their difference) and ``ir_fit.png`` (the fit beside the data). Returns the fit's summary.

    Raises:
      UserError: for a damaged table or one the model cannot be fitted to.
    """
    readings = Readings.read(data)
    result = fit_ir_model(readings)
    out.mkdir(parents=True, exist_ok=True)
    residual = readings.reading - result.predicted
    summary = {"data": str(data), "readings": len(residual), "rms_error": result.rms_error,
               "rms_by_sensor": result.rms_by_sensor, "largest_residual": float(np.max(np.abs(residual))),
               "gains": result.gains.round(4).tolist(), "sensors_fitted": result.fitted,
               "noise_sd_from": "reading_sd" if np.isfinite(readings.reading_sd).any() else "the default"}
    write_json(out / "ir_model.json", result.model.to_dict(fit=summary))
    write_table(out / "ir_fit_residuals.csv", FIT_COLUMNS + ["fitted", "residual"],
                zip(readings.target, readings.distance_mm, readings.heading_deg, readings.sensor, readings.reading,
                    result.predicted, residual))
    _plot_fit(out / "ir_fit.png", readings, result)
    return {**summary, "model": result.model}


def _plot_fit(path: Path, readings: Readings, result: IRFit) -> None:
    def draw(ax, k):
        mine = readings.sensor == k
        ax.scatter(readings.distance_mm[mine], readings.reading[mine], s=8, color="C3", label="data")
        ax.scatter(readings.distance_mm[mine], result.predicted[mine], s=8, marker="x", color="C0", label="fit")
        gain = f"gain {result.gains[k]:.2f}" if k in result.fitted else "too few readings to fit, gain 1"
        ax.set_title(f"sensor {k}: {gain}, RMS {result.rms_by_sensor[k]:.1f}", fontsize=9)

    plt, fig = _sensor_panels(draw, "reading (counts)")
    p, r = result.model.parameters, result.model.response
    fig.suptitle(f"IR model fitted to {len(readings.reading)} readings: lobe {p.lobe_sigma_deg:.1f} deg, offset "
                 f"{r.offset_mm:.2f} mm, RMS {result.rms_error:.1f} counts (every heading shown)")
    fig.tight_layout()
    plotting.save(fig, path, dpi=110)
    plt.close(fig)
