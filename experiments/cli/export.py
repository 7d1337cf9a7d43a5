"""``khepera export`` and ``khepera view``: an experiment's world as plain MJCF, or in MuJoCo's viewer."""

from __future__ import annotations

import os
from pathlib import Path

from experiments.errors import UserError


def add_parser(commands) -> None:
    for name, help_text in (("export", "write an experiment's world as a self-contained MJCF folder"),
                            ("view", "open an experiment's world in MuJoCo's interactive viewer")):
        parser = commands.add_parser(name, help=help_text, description=(
            f"{help_text[0].upper() + help_text[1:]}: an experiment file's world at its start (replication "
            f"--replication), or a khepera run folder's at a recorded moment (--time, default the start)."))
        parser.add_argument("source", nargs="?", type=Path,
                            help="an experiment file (TOML) or a khepera run folder (default: the reference setting)")
        parser.add_argument("--replication", type=int, default=0, help="which replication's world (default 0)")
        parser.add_argument("--time", type=float, default=None, metavar="T",
                            help="a run folder's recorded moment, in simulated seconds (default: the start)")
        if name == "export":
            parser.add_argument("--out", type=Path, default=Path("out/export"),
                                help="the folder to write scene.xml and assets/ into (default out/export)")
        parser.set_defaults(handler=handle_export if name == "export" else handle_view)


def world_of(args):
    """The world the arguments name and the positions of the moment asked for (None: as built)."""
    from experiments.experiment import Experiment
    from experiments.runner.replication import replication_world

    source = args.source
    if args.replication < 0:
        raise UserError(f"--replication must be 0 or more, not {args.replication}")
    if source is not None and source.is_dir():
        from experiments.pictures import RunRecord

        record = RunRecord.open(source, args.replication)
        t = 0.0 if args.time is None else args.time
        if not 0 <= t <= record.duration + 1e-9:
            raise UserError(f"Time {t:g} s is outside the recorded run (0 to {record.duration:g} s)")
        return record.world, (None if args.time is None else record.qpos(t)), f"{source}, {t:g} s"
    if args.time is not None:
        raise UserError("--time needs a run folder: an experiment file has only its start")
    experiment = Experiment.from_toml(source) if source is not None else Experiment()
    if args.replication >= experiment.replications:
        raise UserError(f"The experiment has {experiment.replications} replication(s); --replication "
                        f"{args.replication} is not one of them")
    world, _, _ = replication_world(experiment, args.replication)
    return world, None, str(source or "the reference setting")


def handle_export(args) -> None:
    from mjsim.export import export_world

    world, qpos, what = world_of(args)
    path = export_world(world, args.out, qpos)
    print(f"Exported the world of {what}, replication {args.replication}: {path} and {args.out}/assets/; open it "
          f"with python -m mujoco.viewer --mjcf {path}, its keyframe 'start' the moment exported")


def handle_view(args) -> None:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UserError("There is no display here (DISPLAY is not set), so the viewer cannot open; write the world "
                        "with khepera export and open it where there is one")
    import mujoco
    import mujoco.viewer

    world, qpos, _ = world_of(args)
    if qpos is not None:
        world.data.qpos[:] = qpos
        mujoco.mj_forward(world.model, world.data)
    mujoco.viewer.launch(world.model, world.data)
