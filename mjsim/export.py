"""A built world as plain MJCF: one self-contained folder that MuJoCo (and its viewer) opens without any of
this project's Python.

``export_world`` writes ``scene.xml`` (the world's MjSpec as XML, its meshes' folder named in the compiler)
and ``assets/`` (the meshes), with one keyframe, the moment exported: every position, and the robots' arm
and finger servos holding where they are (their targets and activations at their joints' positions,
wheels still), so that the world stands as it was when stepped from the keyframe.
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import mujoco
import numpy as np

from mjsim import assets


def export_world(world, folder: Path, qpos: np.ndarray | None = None, key: str = "start") -> Path:
    """Write ``world`` into ``folder`` as ``scene.xml`` and ``assets/``; returns the scene's path.

    Args:
      world: a built ``mjsim.World``.
      folder: where to write (made if need be).
      qpos: the positions of the moment to export (a recorded pose, say); by default the world's now, with
        its actuators' targets and activations as they are.
      key: the keyframe's name.
    """
    folder = Path(folder)
    (folder / "assets").mkdir(parents=True, exist_ok=True)
    model = world.model
    data = mujoco.MjData(model)
    if qpos is None:
        data.qpos[:], data.ctrl[:], data.act[:] = world.data.qpos, world.data.ctrl, world.data.act
    else:
        data.qpos[:] = qpos
        _hold_servos(model, data)
    root = ElementTree.fromstring(world.spec.to_xml())
    _exact_poses(root, model)
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ElementTree.SubElement(root, "compiler")
    compiler.set("meshdir", "assets")
    files = {mesh.get("file") for mesh in root.iter("mesh") if mesh.get("file")}
    for name in sorted(files):
        shutil.copyfile(assets.MODELS_DIR / "assets" / name, folder / "assets" / name)
    frames = root.find("keyframe")
    if frames is not None:
        root.remove(frames)
    frames = ElementTree.SubElement(root, "keyframe")
    values = {"qpos": data.qpos, "ctrl": data.ctrl, "act": data.act}
    ElementTree.SubElement(frames, "key", name=key, **{k: _numbers(array) for k, array in values.items() if array.size})
    ElementTree.indent(root, space="  ")
    path = folder / "scene.xml"
    path.write_text("<!-- A Khepera world exported by khepera export: open it with python -m mujoco.viewer --mjcf "
                    "scene.xml, then load its keyframe. -->\n" + ElementTree.tostring(root, encoding="unicode") + "\n")
    return path


ORIENTATIONS = ("quat", "axisangle", "xyaxes", "zaxis", "euler")


def _exact_poses(root: ElementTree.Element, model: mujoco.MjModel) -> None:
    """The poses of the bodies, cameras and lights as the compiled world has them, to the last bit: MuJoCo
    writes its XML with about 7 digits, and positions a tenth of a micrometre off make another trajectory
    within seconds."""
    kinds = {"body": (model.body, "pos", "quat"), "camera": (model.camera, "pos", "quat"),
             "light": (model.light, "pos", "dir")}
    for frame in root.iter("frame"):  # their transforms are in the compiled poses, relative to the body above
        for attribute in ("pos",) + ORIENTATIONS:
            frame.attrib.pop(attribute, None)
        if any(child.tag not in kinds and child.tag != "frame" for child in frame):
            raise ValueError("a frame holds elements whose poses the export does not rewrite")
    for tag, (find, position, orientation) in kinds.items():
        for element in root.iter(tag):
            name = element.get("name")
            if not name:
                continue
            item = find(name)
            for attribute in ORIENTATIONS if orientation == "quat" else ():
                element.attrib.pop(attribute, None)
            element.set(position, _numbers(getattr(item, position)))
            element.set(orientation, _numbers(getattr(item, orientation)))
    # geoms and sites, by their order in the tree (the compiler's: bodies depth first, each one's own first)
    for tag, count, find in (("geom", model.ngeom, model.geom), ("site", model.nsite, model.site)):
        elements = [e for body in _bodies_in_order(root) for e in body if e.tag == tag]
        if len(elements) != count:
            raise ValueError(f"the XML has {len(elements)} {tag}s, the model {count}")
        for i, element in enumerate(elements):
            item = find(i)
            if tag == "geom" and int(item.type[0]) in (mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_SDF):
                continue  # the compiler moves a mesh geom to its mesh's centre: its written pose is right as it is
            for attribute in ORIENTATIONS + ("fromto",):
                element.attrib.pop(attribute, None)
            element.set("pos", _numbers(item.pos))
            element.set("quat", _numbers(item.quat))
            element.set("size", _numbers(item.size))
    actuators = root.find("actuator")
    for element in actuators if actuators is not None else ():
        if element.get("name"):  # a servo's damping from its damping ratio is computed at compile time
            actuator = model.actuator(element.get("name"))
            element.set("gainprm", _numbers(actuator.gainprm))
            element.set("biasprm", _numbers(actuator.biasprm))


def _bodies_in_order(root: ElementTree.Element) -> list[ElementTree.Element]:
    """The worldbody and every body, as the compiler numbers them; frames folded into their body."""
    order = []

    def visit(body):
        flat = _unframed(body)
        order.append(flat)
        for child in flat:
            if child.tag == "body":
                visit(child)

    visit(root.find("worldbody"))
    return order


def _unframed(element: ElementTree.Element) -> list[ElementTree.Element]:
    """The children of a body, those of its frames in their place."""
    out = []
    for child in element:
        out += _unframed(child) if child.tag == "frame" else [child]
    return out


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _hold_servos(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Every position servo's target and activation at its joint's position; every other command 0."""
    data.ctrl[:] = 0.0
    data.act[:] = 0.0
    for a in range(model.nu):
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_gainprm[a, 0] == 0:
            continue
        if model.actuator_biasprm[a, 1] == 0:  # not a position servo (a velocity one: bias on the speed)
            continue
        joint = model.actuator_trnid[a, 0]
        target = float(np.clip(data.qpos[model.jnt_qposadr[joint]], *model.actuator_ctrlrange[a]))
        data.ctrl[a] = target
        if model.actuator_actadr[a] >= 0:
            data.act[model.actuator_actadr[a]] = target
