"""The IR calibration study: readings against distance and heading for a wall, a seed or a robot.

Writes ``ir_response.csv`` (target, distance_mm, heading_deg, sensor, reading, reading_sd),
``ir_response.png`` (per sensor, the best reading over headings against distance, with the measured
real-Khepera curves drawn over it), ``ir_lobes.png`` (polar lobe plots like the paper's figure 3)
and ``ir_calibration.json`` (the fitted response and the model's parameters).
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjsim.ir_bench import IRBench
from mjsim.ir import N_SENSORS, read_wall_table
from experiments import plotting

COLUMNS = ["target", "distance_mm", "heading_deg", "sensor", "reading", "reading_sd"]


def measure(target: str, distances, headings, samples: int, rng: np.random.Generator,
            nominal: bool = False, progress: bool = True) -> np.ndarray:
    """Mean and sd of ``samples`` readings: an array (distances, headings, 8, 2)."""
    bench = IRBench(target, rng, nominal=nominal)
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


def plot_response(path: Path, target: str, distances, result: np.ndarray) -> None:
    plt = plotting.pyplot()
    measured_d, measured_best, _ = read_wall_table()
    median = np.median(measured_best, axis=1)
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5), sharex=True, sharey=True)
    best = result[..., 0].max(axis=1)  # best over headings, (distances, 8)
    for k, ax in enumerate(axes.ravel()):
        ax.plot(distances, best[:, k], "o-", ms=3, color="C0", label=f"simulated ({target})")
        ax.plot(measured_d, measured_best[:, k], "s--", ms=3, color="C3", label="real sensor, wall")
        ax.plot(measured_d, median, ":", color="k", label="real median, wall")
        ax.set_title(f"sensor {k}")
        ax.set_ylim(-20, 1060)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("distance from the body (mm)")
    for ax in axes[:, 0]:
        ax.set_ylabel("reading (best over headings)")
    axes[0, 0].legend(fontsize=7, loc="upper right")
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
