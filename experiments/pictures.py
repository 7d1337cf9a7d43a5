"""Pictures and videos of a 3D run, re-rendered from its recorded poses without simulating again.

``khepera run`` writes ``start.png`` and ``end.png`` (the plan view, the paper's figure 1 as a map) and
``start_photo.png`` and ``end_photo.png`` (the photo view) of its first replication through ``moments``;
``khepera render DIR`` renders any moment, view and replication, and videos. In a video's frames each robot
wears a ring coloured by what it is doing; a panel beside the view carries the simulated time, the mean
cluster size, the legend and the mean cluster size curve as it grows, so nothing hides the arena. Poses
are recorded every second; the frames between them are interpolated (``mjsim.render.interpolate_pose``).
"""

from __future__ import annotations

import functools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers import clustering
from experiments.errors import UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder, last_at, read_poses

CARRYING_COLOUR = (255, 140, 0)
#: The paper's controller's behaviours, as rings show them: what a colour (RGB) says, and which behaviours
#: it stands for. Carrying wins over searching, avoiding, moving back and discriminating: a robot carrying a
#: seed is shown carrying.
PAPER_ACTIVITIES = (
    ("searching", (80, 160, 255), (clustering.SEARCHING,)),
    ("discriminating", (255, 215, 0), (clustering.DISCRIMINATING,)),
    ("avoiding", (170, 90, 255), (clustering.AVOIDING_OBSTACLE, clustering.AVOIDING_DEADLOCK)),
    ("moving back", (0, 200, 200), (clustering.MOVING_BACK,)),
    ("picking up", (40, 200, 60), (clustering.PICKING_UP,)),
    ("carrying", CARRYING_COLOUR, ()),
    ("dropping", (230, 40, 40), (clustering.DROPPING,)),
)
SHOWN_CARRYING_IN = ("searching", "avoiding", "moving back", "discriminating")
#: The colours of another controller's behaviours, in the order it names them (matplotlib's tab10, in RGB).
PALETTE = ((31, 119, 180), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194),
           (127, 127, 127), (188, 189, 34), (23, 190, 207))
NOT_CARRYING_COLOUR = (200, 200, 200)


@dataclass(frozen=True)
class Activities:
    """What the rings and the legend show: (label, colour, behaviours) each, and the labels over which
    carrying a seed wins.

    The paper's controller's behaviours are grouped as ``PAPER_ACTIVITIES``; another controller's each get
    a colour of their own (and carrying wins over none of them). Where the controller reports no behaviour,
    the rings say only whether a robot carries a seed (the world's truth).
    """

    entries: tuple[tuple[str, tuple[int, int, int], tuple[str, ...]], ...]
    carried_over: tuple[str, ...] = ()

    @classmethod
    def of(cls, names: tuple[str, ...]) -> "Activities":
        paper = {b for _, _, behaviours in PAPER_ACTIVITIES for b in behaviours}
        if names and set(names) <= paper:
            return cls(PAPER_ACTIVITIES, SHOWN_CARRYING_IN)
        if names:
            return cls(tuple((name, PALETTE[i % len(PALETTE)], (name,)) for i, name in enumerate(names)))
        return cls((("not carrying", NOT_CARRYING_COLOUR, ()), ("carrying", CARRYING_COLOUR, ())))

    @functools.cached_property
    def _carrying(self) -> int | None:
        """The entry of the world's truth "carrying" (no behaviour of its own), if there is one."""
        return next((i for i, (name, _, b) in enumerate(self.entries) if name == "carrying" and not b), None)

    def index(self, behaviour: str | None, carrying: bool) -> int:
        """The entry a robot doing ``behaviour`` (None: not reported), carrying or not, is shown as."""
        for i, (name, _, behaviours) in enumerate(self.entries):
            if behaviour in behaviours:
                return self._carrying if carrying and name in self.carried_over else i
        return self._carrying if carrying and self._carrying is not None else 0


class RenderingFailed(UserError):
    """Offscreen rendering does not work here; the message says why, in one sentence."""


@dataclass
class RunRecord:
    """One replication of a 3D run folder, ready to render: its world, poses and time series."""

    folder: RunFolder
    experiment: Experiment
    replication: int
    world: object
    poses: object  # experiments.runner.three_d.PoseRecord
    series_times: np.ndarray
    mean_cluster_size: np.ndarray

    @classmethod
    def open(cls, path: Path, replication: int | None = None) -> "RunRecord":
        """The replication (default: the first finished) of the 3D run folder ``path``.

        Raises:
          UserError: for a folder that is not a 3D run folder, a replication it does not hold, or a damaged
            record.
        """
        from experiments.runner.replication import replication_world

        folder = RunFolder(path)
        meta = folder.metadata()
        if meta["simulator"] != "3d":
            raise UserError(f"{path} is a {meta['simulator'].upper()} run, which has no poses to render; "
                            f"give a khepera run folder")
        done = folder.done_replications()
        if not done:
            raise UserError(f"{path} holds no finished replication yet")
        if replication is None:
            replication = done[0]
        if replication not in done:
            raise UserError(f"{path} holds no replication {replication}; it has {', '.join(map(str, done))}")
        experiment = Experiment.from_dict(meta["experiment"], f"{path}/run.json")
        world, _, _ = replication_world(experiment, replication)
        poses = read_poses(folder.replication_dir(replication) / "poses.npz", experiment.robots, world.model.nq)
        series = folder.table("timeseries.csv", replication)
        return cls(folder, experiment, replication, world, poses, series["time_s"], series["mean_cluster_size"])

    @property
    def duration(self) -> float:
        return float(self.poses.times[-1])

    def qpos(self, t: float) -> np.ndarray:
        from mjsim.render import interpolate_pose

        return interpolate_pose(self.world.model, self.poses.times, self.poses.qpos, t)

    def mean_size(self, t: float) -> float:
        return float(self.mean_cluster_size[last_at(self.series_times, t)])

    @functools.cached_property
    def legend(self) -> Activities:
        return Activities.of(self.poses.names)

    def activities(self, t: float) -> list[int]:
        """What each robot is shown doing at ``t``: an index in ``legend.entries``."""
        i = self.poses.at(t)
        names, legend = self.poses.names, self.legend
        return [legend.index(names[code] if code >= 0 else None, bool(carrying))
                for code, carrying in zip(self.poses.behaviour[i], self.poses.carrying[i])]


def moments(record: RunRecord, times: list[float], views: list[str], out: Path, prefix: str = "",
            annotate: bool = False) -> list[str]:
    """PNG files of ``record`` at ``times`` through ``views``; returns their names.

    Raises:
      RenderingFailed: where offscreen rendering does not work.
    """
    from mjsim import render

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for view in views:
        camera = open_view(record.world, view)
        try:
            for t in times:
                image = camera.render(record.qpos(t))
                if annotate:
                    image = annotated(image, camera, record, t)
                name = f"{prefix or 't' + _seconds(t)}{'' if view == 'top' else '_' + view}.png"
                render.save_png(out / name, image)
                written.append(name)
        finally:
            camera.close()
    return written


def _seconds(t: float) -> str:
    return f"{t:g}s".replace(".", "_")


def open_view(world, view: str, size: tuple[int, int] | None = None):
    """An ``mjsim.render.ArenaView`` of ``world``.

    Raises:
      RenderingFailed: where offscreen rendering does not work (no OpenGL, say), in one sentence.
    """
    from mjsim import render

    problem = render.unavailable()
    if problem:
        raise RenderingFailed(problem)
    try:
        return render.ArenaView(world, view, size=size)
    except Exception as error:
        raise RenderingFailed(f"Offscreen rendering failed ({type(error).__name__}: {str(error).strip()})")


def start_and_end(folder: RunFolder, video: bool = False) -> tuple[list[str], str | None]:
    """``start.png``, ``end.png``, ``start_photo.png``, ``end_photo.png`` and (``video``) ``video.mp4`` of
    the folder's first finished replication: the names written, and why the others were not (None: all
    were), so that the records stay whole where there is no OpenGL."""
    record = RunRecord.open(folder.path)
    written = []
    try:
        for prefix, t in (("start", 0.0), ("end", record.duration)):
            written += moments(record, [t], ["top", "photo"], folder.path, prefix=prefix)
        if video:
            render_video(record, folder.path / "video.mp4")
            written.append("video.mp4")
    except RenderingFailed as error:
        return written, f"no pictures: {str(error).rstrip('.')}"
    return written, None


def render_video(record: RunRecord, path: Path, view: str = "top", speed: float = 10.0, fps: int = 30,
                 size: tuple[int, int] | None = (640, 640), progress: bool | None = None) -> int:
    """A video of ``record`` at ``speed`` simulated seconds per second, annotated; returns its frames."""
    from tqdm import tqdm

    from mjsim import render

    if view == "photo" and size == (640, 640):
        size = (864, 640)  # whole macroblocks of 16 pixels
    camera = open_view(record.world, view, size=size)
    times = np.arange(0.0, record.duration + 1e-9, speed / fps)
    bar = tqdm(total=len(times), unit="frame", desc=f"video {path.name}",
               disable=not (sys.stderr.isatty() if progress is None else progress))

    def frames():
        for t in times:
            yield annotated(camera.render(record.qpos(t)), camera, record, t)
            bar.update(1)

    try:
        render.save_video(path, frames(), fps=fps)
    finally:
        bar.close()
        camera.close()
    return len(times)


def annotated(image: np.ndarray, camera, record: RunRecord, t: float) -> np.ndarray:
    """The frame ``camera`` (an ``ArenaView``) just rendered, each robot ringed in the colour of what it is
    doing, beside a panel on its right with the time, the mean cluster size, the legend and the curve so far:
    nothing but the rings is drawn over the arena."""
    import cv2

    image = np.ascontiguousarray(image)
    height = image.shape[0]
    scale = height / 720
    data = camera.rendered  # the poses the image shows
    projection = camera.camera(data=data)
    world = record.world
    centres = data.xpos[world.robot_body_ids].copy()
    centres[:, 2] = 0.05
    pixels = projection.project(centres)
    edge = projection.project(centres + [world.robot_radius + 0.012, 0, 0])
    entries = record.legend.entries
    for (u, v), (eu, ev), what in zip(pixels, edge, record.activities(t)):
        radius = max(4, int(round(np.hypot(eu - u, ev - v))))
        cv2.circle(image, (int(round(u)), int(round(v))), radius, entries[what][1], max(2, int(3 * scale)),
                   cv2.LINE_AA)
    return np.concatenate([image, _panel(record, t, height)], axis=1)


PANEL_WIDTH = 300  # pixels beside a frame 720 pixels high; in proportion for others, in whole 16s (video codecs)
PANEL_SHADE = (38, 38, 38)


def _panel(record: RunRecord, t: float, height: int) -> np.ndarray:
    """The panel beside a frame ``height`` pixels high: the time, the mean cluster size, the legend and the
    mean cluster size from 0 to ``t`` on the run's full scale."""
    import cv2

    scale = height / 720
    width = 16 * math.ceil(PANEL_WIDTH * scale / 16)
    panel = np.full((height, width, 3), PANEL_SHADE, np.uint8)
    thick = max(1, int(round(2 * scale)))
    margin = int(16 * scale)
    _label(panel, f"t = {t:.0f} s", (margin, int(44 * scale)), 1.0 * scale, thick)
    size = record.mean_size(t)
    _label(panel, "mean cluster size", (margin, int(84 * scale)), 0.6 * scale, max(1, thick - 1))
    _label(panel, f"{size:.2f}" if np.isfinite(size) else "-", (margin, int(126 * scale)), 1.2 * scale, thick)
    entries = record.legend.entries
    for i, (name, colour, _) in enumerate(entries):  # the legend
        y = int((176 + 28 * i) * scale)
        cv2.circle(panel, (margin + int(8 * scale), y - int(6 * scale)), int(8 * scale), colour, -1, cv2.LINE_AA)
        _label(panel, name, (margin + int(26 * scale), y), 0.6 * scale, max(1, thick - 1))
    # the curve, in a light box below the legend
    x0, x1 = margin, width - margin
    y0, y1 = int((176 + 28 * len(entries) + 24) * scale), height - int(36 * scale)
    finite = record.mean_cluster_size[np.isfinite(record.mean_cluster_size)]
    top = max(2.0, math.ceil(float(finite.max(initial=1.0)) * 1.1 * 2) / 2)  # in half seeds
    _label(panel, f"mean cluster size, 0 to {top:g}", (x0, y0 - int(8 * scale)), 0.45 * scale, 1)
    panel[y0:y1, x0:x1] = 235
    keep = record.series_times <= t
    if keep.sum() > 1:
        xs = x0 + record.series_times[keep] / record.duration * (x1 - x0 - 1)
        ys = y1 - 1 - np.nan_to_num(record.mean_cluster_size[keep], nan=0.0) / top * (y1 - y0 - 1)
        cv2.polylines(panel, [np.column_stack([xs, ys]).astype(np.int32)], False, (30, 60, 200),
                      max(1, int(2 * scale)), cv2.LINE_AA)
    _label(panel, "0 s", (x0, y1 + int(20 * scale)), 0.45 * scale, 1)
    end = f"{record.duration:g} s"
    (text_width, _), _ = cv2.getTextSize(end, cv2.FONT_HERSHEY_SIMPLEX, 0.45 * scale, 1)
    _label(panel, end, (x1 - text_width, y1 + int(20 * scale)), 0.45 * scale, 1)
    return panel


def _label(image, text, origin, size, thick) -> None:
    import cv2

    cv2.putText(image, text, origin, cv2.FONT_HERSHEY_SIMPLEX, size, (255, 255, 255), thick, cv2.LINE_AA)
