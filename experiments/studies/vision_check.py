"""Clusters measured from pictures against the ground truth: ``khepera measure DIR --from-images``.

For every recorded moment (every ``every`` seconds) of a 3D run folder's replications, this renders the plan
view from the recorded poses, measures it with ``mjsim.vision`` and sets it beside the ground truth of the
same moment:

- ``seeds_on_floor``: the seeds not held up (``mjsim.clusters``);
- ``seeds_hidden``: those of them a camera above cannot make out: less than ``VISIBLE`` of the seed shows in
  the picture (the renderer's segmentation as it is, and without the robots and the carried seeds), or it touches a gripper in
  the picture (the arm's or the fingers' pixels within ``TOUCH_PX`` of its own): in the fingers' grasp, or
  under the arm, where a picture cannot tell it from a seed held up;
- ``mean_cluster_size``: the ground truth's, from ``timeseries.csv``.

By default the seeds are followed from moment to moment (``mjsim.vision.SeedTracker``, told how many seeds the
experiment laid out): a seed hidden by a robot is counted where it was last seen, and the vision is right at a
moment when it counts every seed on the floor, hidden or not. With ``track=False`` (``--per-frame``) each picture is read alone, and the vision is
right when it sees as many seeds as lie on the floor and are not hidden. Its mean
cluster size is compared with the ground truth's twice: with all the seeds on the floor (``timeseries.csv``),
which a picture alone cannot match while a robot covers a seed, and with the seeds it can see (the ground truth's
cluster rule applied to the true centres of the seeds not hidden), which measures the vision itself. The
summary (``vision.json``) gives both, and how often a seed is hidden, and more than half covered.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.records import RunFolder, write_csv, write_json

COLUMNS = ["replication", "time_s", "seeds_seen", "clusters_seen", "mean_cluster_size_seen", "seeds_on_floor",
           "seeds_hidden", "mean_cluster_size"]
VISIBLE = 0.5  # of a seed's pixels with no robot in the way
SIZE = (1280, 1280)  # the plan view's pixels: 1.6 px a mm over the 80 cm arena


@dataclass
class Moment:
    replication: int
    time_s: float
    seeds_seen: int
    clusters_seen: int
    mean_cluster_size_seen: float
    seeds_on_floor: int
    seeds_hidden: int
    mean_cluster_size: float
    mean_cluster_size_visible: float  # the ground truth's, over the seeds not hidden
    seeds_covered: int  # of the hidden: those less than VISIBLE in sight
    tracked: bool = True  # seeds followed across moments (mjsim.vision.SeedTracker), not each picture alone

    def row(self) -> list:
        return [self.replication, self.time_s, self.seeds_seen, self.clusters_seen, self.mean_cluster_size_seen,
                self.seeds_on_floor, self.seeds_hidden, self.mean_cluster_size]

    @property
    def count_right(self) -> bool:
        """Followed across moments, the vision must count every seed on the floor; a picture alone, those it
        shows."""
        return self.seeds_seen == self.seeds_on_floor - (0 if self.tracked else self.seeds_hidden)

    def size_error(self, truth: float) -> float:
        """The relative error of the mean cluster size seen against ``truth``; nan where either is."""
        if not (math.isfinite(truth) and math.isfinite(self.mean_cluster_size_seen)):
            return float("nan")
        return abs(self.mean_cluster_size_seen / truth - 1)


def part_geoms(world, bodies: tuple[str, ...]) -> np.ndarray:
    """The ids of the geoms of every robot's ``bodies`` (say, its fingers)."""
    model = world.model
    ids = {model.body(p + name).id for p in world.robot_prefixes for name in bodies}
    return np.array([g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in ids], dtype=int)


def hidden_seeds(view, world, qpos, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which of the seeds on the floor (mask ``floor``) a camera above cannot make out (module docstring):
    masks over all seeds of those hidden, and of those hidden because less than ``VISIBLE`` of them shows."""
    from mjsim.vision import touching

    seen = view.segmentation(qpos)
    # each seed as it would show with no robot (their meshes are group 2) and no carried seed in the way
    away = qpos.copy()
    model = world.model
    for i in np.flatnonzero(~floor):
        adr = model.jnt_qposadr[model.body_jntadr[world.seed_body_ids[i]]]
        away[adr + 2] = -1.0  # a metre under the floor
    alone = view.segmentation(away, hide_groups=(2,))
    gripper = part_geoms(world, ("gripper_arm", "left_finger", "right_finger"))
    near_gripper = touching(np.isin(seen, gripper))
    size = world.model.ngeom + 1
    visible = np.bincount(seen.ravel() + 1, minlength=size)[1:]
    unhidden = np.bincount(alone.ravel() + 1, minlength=size)[1:]
    in_touch = np.bincount(seen[near_gripper] + 1, minlength=size)[1:]
    ids = world.seed_geom_ids
    covered = floor & ((unhidden[ids] == 0) | (visible[ids] < VISIBLE * unhidden[ids]))
    return covered | (floor & (in_touch[ids] >= 3)), covered


def measure_run(path: Path, every: float = 10.0, progress: bool | None = None, track: bool = True) -> list[Moment]:
    """Every replication of the run folder at ``path``, every ``every`` seconds: its seeds followed from
    moment to moment (``track``, ``mjsim.vision.SeedTracker``) or found in each picture alone."""
    from tqdm import tqdm

    from experiments.pictures import RunRecord, open_view
    from mjsim import vision
    from mjsim.clusters import held_up, measure

    folder = RunFolder(path)
    first = RunRecord.open(path)
    moments: list[Moment] = []
    replications = folder.done_replications()
    times = np.arange(0.0, first.duration + 1e-9, every)
    bar = tqdm(total=len(replications) * len(times), unit="moment", desc="measuring",
               disable=not (sys.stderr.isatty() if progress is None else progress))
    try:
        for replication in replications:
            record = RunRecord.open(path, replication)
            world = record.world
            view = open_view(world, "top", size=SIZE)
            tracker = vision.SeedTracker(world.half_side, record.experiment.cluster_distance, world.seed_radius,
                                         world.config.seeds)
            try:
                for t in times:
                    qpos = record.qpos(t)
                    image = view.render(qpos)
                    seen = tracker.update(image, view.camera(qpos)) if track else vision.measure(
                        image, view.camera(qpos), world.half_side, record.experiment.cluster_distance,
                        world.seed_radius)
                    centres = view.pose(qpos).geom_xpos[world.seed_geom_ids].copy()
                    floor = ~held_up(centres)
                    hidden, covered = hidden_seeds(view, world, qpos, floor)
                    visible = centres[floor & ~hidden]
                    moments.append(Moment(replication, float(t), len(seen.seeds), seen.n_clusters,
                                          seen.mean_cluster_size, int(floor.sum()), int(hidden.sum()),
                                          record.mean_size(t),
                                          measure(visible, record.experiment.cluster_distance).mean_cluster_size,
                                          int(covered.sum()), track))
                    bar.update(1)
            finally:
                view.close()
    finally:
        bar.close()
    return moments


def summarise(moments: list[Moment]) -> dict:
    """The shares of ``moments`` (a non-empty list) where the vision was right, and where seeds were hidden."""
    def within(truths) -> float:
        errors = np.array([m.size_error(t) for m, t in zip(moments, truths)])
        finite = errors[np.isfinite(errors)]
        return float(np.mean(finite <= 0.05)) if len(finite) else float("nan")

    def count_right(hidden: bool) -> float | None:
        mine = [m.count_right for m in moments if (m.seeds_hidden > 0) == hidden]
        return float(np.mean(mine)) if mine else None

    return {"moments": len(moments),
            "count_right": float(np.mean([m.count_right for m in moments])),
            # where the vision errs: at the moments a robot hides a seed on the floor, or at the others
            "count_right_with_none_hidden": count_right(False),
            "count_right_with_one_hidden": count_right(True),
            "size_within_5_percent": within([m.mean_cluster_size for m in moments]),
            "size_within_5_percent_of_visible": within([m.mean_cluster_size_visible for m in moments]),
            "moments_with_hidden_seeds": float(np.mean([m.seeds_hidden > 0 for m in moments])),
            "moments_with_covered_seeds": float(np.mean([m.seeds_covered > 0 for m in moments])),
            "hidden_seeds_per_moment": float(np.mean([m.seeds_hidden for m in moments]))}


def write(path: Path, moments: list[Moment]) -> dict:
    """``timeseries_vision.csv``, ``vision.json`` (the summary) and ``vision.png`` in ``path``; returns the
    summary."""
    from experiments import plotting

    write_csv(path / "timeseries_vision.csv", COLUMNS, [m.row() for m in moments])
    summary = summarise(moments)
    write_json(path / "vision.json", summary)
    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for r in sorted({m.replication for m in moments}):
        mine = [m for m in moments if m.replication == r]
        t = [m.time_s for m in mine]
        ax.plot(t, [m.mean_cluster_size for m in mine], color="C0", lw=1.2, label="ground truth" if r == 0 else None)
        ax.plot(t, [m.mean_cluster_size_seen for m in mine], "o", color="C1", ms=3,
                label="measured from the plan view" if r == 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("mean cluster size (seeds)")
    ax.set_title(f"Clusters from pictures: seed count right in {summary['count_right']:.1%} of moments; size within "
                 f"5 % in {summary['size_within_5_percent']:.1%}\n(of the seeds it can see: "
                 f"{summary['size_within_5_percent_of_visible']:.1%}; a seed hidden in "
                 f"{summary['moments_with_hidden_seeds']:.1%})", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    plotting.save(fig, path / "vision.png", dpi=120)
    plt.close(fig)
    return summary
