"""Pictures of a 3D run from its recorded poses: the arena at the start and the end (the paper's figure 1),
and a video."""

from __future__ import annotations

import sys

from experiments.records import RunFolder


def start_and_end(folder: RunFolder, experiment, video: bool = False) -> list[str]:
    """``start.png``, ``end.png`` and (``video``) ``video.mp4`` of the first finished replication; the names
    written. Without OpenGL the records stay complete and a sentence says why there are no pictures."""
    from experiments.runner.three_d import load_poses, replication_world
    from mjsim import render

    done = folder.done_replications()
    if not done:
        return []
    index = done[0]
    _, poses = load_poses(folder, index)
    world, _, _ = replication_world(experiment, index)
    try:
        camera = render.ArenaCamera(world)
    except Exception as error:  # no OpenGL here
        print(f"khepera: no pictures: offscreen rendering failed ({error}).", file=sys.stderr)
        return []
    written = ["start.png", "end.png"]
    try:
        render.save_png(folder.path / "start.png", camera.render(poses[0]))
        render.save_png(folder.path / "end.png", camera.render(poses[-1]))
        if video:
            render.save_video(folder.path / "video.mp4", (camera.render(q) for q in poses), fps=30)
            written.append("video.mp4")
    finally:
        camera.close()
    return written
