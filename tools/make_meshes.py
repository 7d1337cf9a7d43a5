"""Generate the Khepera's visual meshes (models/assets/*.stl) with trimesh.

The meshes are for looks only; collision geometry in khepera.xml stays primitive.
Every mesh is written in the frame of the body that uses it, in metres, so the
MJCF places them with no offset. Run from the repository root:

    python tools/make_meshes.py
"""

from pathlib import Path

import numpy as np
import trimesh
from trimesh.creation import annulus, box, cylinder

ASSETS = Path(__file__).resolve().parent.parent / "models" / "assets"
BODY_RADIUS = 0.0275
SECTIONS = 48


def _z_cylinder(radius, z0, z1, sections=SECTIONS):
    mesh = cylinder(radius=radius, height=z1 - z0, sections=sections)
    mesh.apply_translation([0, 0, (z0 + z1) / 2])
    return mesh


def base_shell():
    """The base: a black cylinder, the green edge of a circuit board, a narrower top."""
    lower = _z_cylinder(BODY_RADIUS, 0.003, 0.020)
    board = _z_cylinder(BODY_RADIUS - 0.0005, 0.020, 0.0235)
    upper = _z_cylinder(BODY_RADIUS - 0.0015, 0.0235, 0.030)
    shell = trimesh.util.concatenate([lower, board, upper])
    return shell


def turret():
    """The Gripper turret: a housing on the base and the arm's motor block on top."""
    housing = _z_cylinder(BODY_RADIUS - 0.001, 0.030, 0.041)
    block = box(extents=[0.022, 0.036, 0.010])
    block.apply_translation([0.002, 0, 0.046])
    return trimesh.util.concatenate([housing, block])


def reflecting_band():
    band = annulus(r_min=BODY_RADIUS - 0.0002, r_max=0.0282, height=0.020, sections=SECTIONS)
    band.apply_translation([0, 0, 0.015])
    return band


def wheel():
    """A tyre on a hub, axis along y (the wheel joint's axis)."""
    tyre = annulus(r_min=0.0055, r_max=0.00765, height=0.0028, sections=32)
    hub = cylinder(radius=0.0056, height=0.0022, sections=24)
    mesh = trimesh.util.concatenate([tyre, hub])
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return mesh


def arm():
    """Two side plates from the pivot (origin) forward and down to the hand, and a cross bar."""
    length = np.hypot(0.030, 0.022)
    angle = np.arctan2(-0.022, 0.030)
    parts = []
    for side in (1, -1):
        plate = box(extents=[length, 0.0025, 0.008])
        plate.apply_translation([length / 2, 0, 0])
        plate.apply_transform(trimesh.transformations.rotation_matrix(-angle, [0, 1, 0]))
        plate.apply_translation([0, side * 0.016, 0])
        parts.append(plate)
    hand = box(extents=[0.010, 0.046, 0.006])
    hand.apply_translation([0.030, 0, -0.020])
    axle = cylinder(radius=0.003, height=0.036, sections=16)
    axle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return trimesh.util.concatenate(parts + [hand, axle])


def finger():
    """The left finger in its own body frame (pad inner face at y = 0); the right one is mirrored."""
    blade = box(extents=[0.010, 0.003, 0.021])
    blade.apply_translation([0, 0.0015, -0.0105])
    tip = box(extents=[0.012, 0.0045, 0.003])
    tip.apply_translation([0, 0.00225, -0.0195])
    return trimesh.util.concatenate([blade, tip])


def main():
    ASSETS.mkdir(parents=True, exist_ok=True)
    meshes = {
        "base_shell": base_shell(),
        "turret": turret(),
        "reflecting_band": reflecting_band(),
        "wheel": wheel(),
        "arm": arm(),
        "left_finger": finger(),
    }
    right = finger()
    right.apply_transform(np.diag([1.0, -1.0, 1.0, 1.0]))
    right.invert()  # the mirror turns the faces inside out
    meshes["right_finger"] = right
    for name, mesh in meshes.items():
        mesh.export(ASSETS / f"{name}.stl")
        print(f"{name}.stl: {len(mesh.faces)} faces")


if __name__ == "__main__":
    main()
