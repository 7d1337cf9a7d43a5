"""Worlds a user can open and reuse: ``khepera export`` writes plain MJCF that steps as the built world does."""

import subprocess
import sys

import mujoco
import numpy as np

from mjsim import WorldConfig, build_world
from mjsim.export import export_world


def khepera(*args, **options):
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], capture_output=True, text=True,
                          timeout=300, **options)


def test_an_exported_world_is_the_built_world_and_steps_like_it(tmp_path):
    world = build_world(WorldConfig(arena=0.8, robots=3, seeds=12, seed=5))
    path = export_world(world, tmp_path / "export")
    model = mujoco.MjModel.from_xml_path(str(path))  # plain MuJoCo, from any folder
    for name in dir(world.model):
        mine, theirs = getattr(world.model, name, None), getattr(model, name, None)
        if isinstance(mine, np.ndarray) and not name.startswith(("_", "key_", "name")) and not name.endswith("adr") \
                and mine.dtype.kind in "fi":
            assert np.array_equal(mine, theirs), name  # to the last bit
    data, built = mujoco.MjData(model), mujoco.MjData(world.model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    built.qpos[:], built.ctrl[:], built.act[:] = world.data.qpos, world.data.ctrl, world.data.act
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    for step in range(1000):  # 5 s of random commands, robots driving into seeds and each other
        if step % 40 == 0:
            data.ctrl[:] = built.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
        mujoco.mj_step(world.model, built)
    assert np.array_equal(data.qpos, built.qpos)
    assert sorted(p.name for p in (tmp_path / "export" / "assets").iterdir()) == sorted(
        {model.mesh(i).name.split("/")[-1] + ".stl" for i in range(model.nmesh)})


def test_a_recorded_moment_exports_with_its_servos_holding(tmp_path):
    from experiments.experiment import Experiment
    from experiments.pictures import RunRecord
    from experiments.runs import run_3d

    run_3d(Experiment(robots=2, seeds=6, arena=0.5, duration=20, seed=2), tmp_path / "run", progress=False,
           pictures=False)
    result = khepera("export", str(tmp_path / "run"), "--time", "12.5", "--out", str(tmp_path / "moment"))
    assert result.returncode == 0, result.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "moment" / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    record = RunRecord.open(tmp_path / "run")
    assert np.array_equal(data.qpos, record.qpos(12.5))
    start = data.qpos.copy()
    mujoco.mj_step(model, data, nstep=200)  # one second: nothing was moving much, and nothing flies off
    assert np.abs(data.qpos - start).max() < 0.05 and not data.warning.number.any()


def test_the_commands_refuse_in_one_sentence(tmp_path):
    import os

    for args in (["export", str(tmp_path / "nothing.toml")], ["export", "--time", "3"],
                 ["export", "--replication", "4"], ["view"]):
        result = khepera(*args, "--out" if args[0] == "export" else "--replication",
                         str(tmp_path / "out") if args[0] == "export" else "0",
                         env={k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")})
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert result.returncode == 2 and len(lines) == 1 and lines[0].startswith("khepera: "), (args, result.stderr)
