"""Casting the IR sensors' rays against a world's primitive geoms, compiled with numba.

``mujoco.mj_multiRay`` casts the rays of one origin per call, and its fixed cost per call (about 8 us
here, for the bounding angles of every geom) outweighs the rays themselves when each of 24 sensors casts
27 rays every 20 ms. ``cast`` does every sensor of every robot in one call: for each sensor it keeps the
geoms whose bounding sphere comes within ``cutoff`` of its origin (the rule ``mj_multiRay`` applies; planes
are always kept), then intersects each ray with them analytically and reports the nearest hit, its
distance and the cosine of its incidence.
``tests/test_raycast.py`` checks it against MuJoCo's ``mju_rayGeom`` and ``mj_multiRay``, hit for hit.

Geoms are looked up in ``geoms`` (their ids); a geom whose ``owner`` equals a sensor's robot is invisible
to that sensor (a robot does not see its own body, wheels, arm or fingers).
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)
SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)
CAPSULE = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
ELLIPSOID = int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)
CYLINDER = int(mujoco.mjtGeom.mjGEOM_CYLINDER)
BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
SUPPORTED = {PLANE: "plane", SPHERE: "sphere", CAPSULE: "capsule", ELLIPSOID: "ellipsoid", CYLINDER: "cylinder",
             BOX: "box"}
_EPS = 1e-15  # as mjMINVAL


@numba.njit(cache=True, nogil=True)
def _nearest_root(a, b, c):
    """The smallest non-negative x with a x^2 + 2 b x + c = 0, or -1."""
    det = b * b - a * c
    if det < _EPS:
        return -1.0
    det = np.sqrt(det)
    x0 = (-b - det) / a
    if x0 >= 0:
        return x0
    x1 = (-b + det) / a
    return x1 if x1 >= 0 else -1.0


@numba.njit(cache=True, nogil=True)
def _hit(kind, s0, s1, s2, p, v, normal):
    """Distance along the ray p + x v (geom frame, v a unit vector) to a geom of sizes s0, s1, s2, or -1.

    Writes the surface normal at the hit (geom frame) into ``normal``.
    """
    if kind == PLANE:
        if v[2] > -_EPS:
            return -1.0
        x = -p[2] / v[2]
        if x < 0 or (s0 > 0 and abs(p[0] + x * v[0]) > s0) or (s1 > 0 and abs(p[1] + x * v[1]) > s1):
            return -1.0
        normal[0], normal[1], normal[2] = 0.0, 0.0, 1.0
        return x
    if kind == SPHERE:
        x = _nearest_root(1.0, p[0] * v[0] + p[1] * v[1] + p[2] * v[2],
                          p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - s0 * s0)
        if x >= 0:
            for k in range(3):
                normal[k] = (p[k] + x * v[k]) / s0
        return x
    if kind == ELLIPSOID:  # (p + x v)' S (p + x v) = 1 with S = diag(1 / size^2)
        i0, i1, i2 = 1.0 / (s0 * s0), 1.0 / (s1 * s1), 1.0 / (s2 * s2)
        x = _nearest_root(i0 * v[0] * v[0] + i1 * v[1] * v[1] + i2 * v[2] * v[2],
                          i0 * v[0] * p[0] + i1 * v[1] * p[1] + i2 * v[2] * p[2],
                          i0 * p[0] * p[0] + i1 * p[1] * p[1] + i2 * p[2] * p[2] - 1.0)
        if x >= 0:  # the normal is the gradient S (p + x v), normalised
            normal[0], normal[1], normal[2] = i0 * (p[0] + x * v[0]), i1 * (p[1] + x * v[1]), i2 * (p[2] + x * v[2])
            length = np.sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2])
            for k in range(3):
                normal[k] /= length
        return x
    if kind == BOX:
        half = (s0, s1, s2)
        best = -1.0
        for axis in range(3):
            if abs(v[axis]) <= _EPS:
                continue
            j, k = (axis + 1) % 3, (axis + 2) % 3
            for side in (-1.0, 1.0):
                x = (side * half[axis] - p[axis]) / v[axis]
                if x >= 0 and (best < 0 or x < best) and abs(p[j] + x * v[j]) <= half[j] \
                        and abs(p[k] + x * v[k]) <= half[k]:
                    best = x
                    normal[0], normal[1], normal[2] = 0.0, 0.0, 0.0
                    normal[axis] = side
        return best
    # cylinder and capsule (radius s0, half-length s1 along z): the round side first
    best = -1.0
    a = v[0] * v[0] + v[1] * v[1]
    if a > _EPS:
        x = _nearest_root(a, v[0] * p[0] + v[1] * p[1], p[0] * p[0] + p[1] * p[1] - s0 * s0)
        if x >= 0 and abs(p[2] + x * v[2]) <= s1:
            best = x
            normal[0], normal[1], normal[2] = (p[0] + x * v[0]) / s0, (p[1] + x * v[1]) / s0, 0.0
    if kind == CYLINDER:
        if abs(v[2]) > _EPS:
            for side in (-1.0, 1.0):
                x = (side * s1 - p[2]) / v[2]
                if x >= 0 and (best < 0 or x < best):
                    qx, qy = p[0] + x * v[0], p[1] + x * v[1]
                    if qx * qx + qy * qy <= s0 * s0:
                        best = x
                        normal[0], normal[1], normal[2] = 0.0, 0.0, side
        return best
    for side in (-1.0, 1.0):  # capsule: the hemispheres at its ends
        cz = p[2] - side * s1
        x = _nearest_root(1.0, p[0] * v[0] + p[1] * v[1] + cz * v[2],
                          p[0] * p[0] + p[1] * p[1] + cz * cz - s0 * s0)
        if x >= 0 and side * (p[2] + x * v[2]) >= s1 and (best < 0 or x < best):
            best = x
            normal[0], normal[1] = (p[0] + x * v[0]) / s0, (p[1] + x * v[1]) / s0
            normal[2] = (cz + x * v[2]) / s0
    return best


@numba.njit(cache=True, nogil=True)
def cast(cams, cam_xpos, cam_xmat, local_directions, sensor_robot, geoms, kind, size, rbound, owner, xpos, xmat,
         cutoff, out_dirs, out_geom, out_dist, out_cos):
    """Cast every sensor's rays; nearest hit per ray.

    Args:
      cams: (S,) the sensors' camera ids; cam_xpos (ncam, 3) and cam_xmat (ncam, 9) are the world's.
      local_directions: (S, N, 3) unit ray directions in each sensor's camera frame.
      sensor_robot: (S,) the robot each sensor belongs to.
      geoms: (G,) ids of the geoms the rays may hit; kind, size (G, 3), rbound and owner (-1 for none)
        are theirs, in the same order.
      xpos, xmat: the world's ``data.geom_xpos`` (ngeom, 3) and ``data.geom_xmat`` (ngeom, 9).
      cutoff: geoms whose bounding sphere lies farther than this (m) from a sensor are not tried; planes
        always are. This is ``mj_multiRay``'s rule, so a hit can lie beyond it (on a long wall, say).
      out_dirs: (S, N, 3) output: the ray directions in the world frame.
      out_geom, out_dist, out_cos: (S, N) outputs: geom id (-1 for a miss), distance (-1 for a miss) and
        the absolute cosine between the ray and the surface normal.
    """
    n_sensors, n_rays = out_geom.shape
    near = np.empty(geoms.shape[0], dtype=np.int64)
    p = np.empty(3)
    v = np.empty(3)
    normal = np.empty(3)
    for s in range(n_sensors):
        cam = cams[s]
        ox, oy, oz = cam_xpos[cam, 0], cam_xpos[cam, 1], cam_xpos[cam, 2]
        for r in range(n_rays):
            for k in range(3):
                out_dirs[s, r, k] = (local_directions[s, r, 0] * cam_xmat[cam, 3 * k]
                                     + local_directions[s, r, 1] * cam_xmat[cam, 3 * k + 1]
                                     + local_directions[s, r, 2] * cam_xmat[cam, 3 * k + 2])
        count = 0
        for i in range(geoms.shape[0]):
            if owner[i] == sensor_robot[s]:
                continue
            if kind[i] != PLANE:
                g = geoms[i]
                dx, dy, dz = xpos[g, 0] - ox, xpos[g, 1] - oy, xpos[g, 2] - oz
                reach = cutoff + rbound[i]
                if dx * dx + dy * dy + dz * dz > reach * reach:
                    continue
            near[count] = i
            count += 1
        for r in range(n_rays):
            vx, vy, vz = out_dirs[s, r, 0], out_dirs[s, r, 1], out_dirs[s, r, 2]
            best, best_geom, best_cos = -1.0, -1, 0.0
            for c in range(count):
                i = near[c]
                g = geoms[i]
                dx, dy, dz = ox - xpos[g, 0], oy - xpos[g, 1], oz - xpos[g, 2]
                if kind[i] != PLANE:  # the ray must pass through the bounding sphere, ahead of its origin
                    along = -(dx * vx + dy * vy + dz * vz)
                    miss2 = dx * dx + dy * dy + dz * dz - along * along
                    rb = rbound[i]
                    if miss2 > rb * rb or along < -rb or (best >= 0 and along - rb > best):
                        continue
                for k in range(3):  # into the geom's frame: R^T (o - pos) and R^T v
                    p[k] = xmat[g, k] * dx + xmat[g, 3 + k] * dy + xmat[g, 6 + k] * dz
                    v[k] = xmat[g, k] * vx + xmat[g, 3 + k] * vy + xmat[g, 6 + k] * vz
                x = _hit(kind[i], size[i, 0], size[i, 1], size[i, 2], p, v, normal)
                if x >= 0 and (best < 0 or x < best):
                    best, best_geom = x, g
                    best_cos = abs(normal[0] * v[0] + normal[1] * v[1] + normal[2] * v[2])
            out_geom[s, r] = best_geom
            out_dist[s, r] = best
            out_cos[s, r] = best_cos


@numba.njit(cache=True, nogil=True)
def irradiance(hit_geom, hit_dist, hit_cos, weights, reflectance, offset_mm, out):
    """Sum each sensor's rays into its irradiance: w * reflectance * cos / max(r_mm + offset, 1)^2 per hit.

    Args:
      hit_geom, hit_dist, hit_cos: (S, N) what ``cast`` wrote.
      weights: (S, N) the rays' weights; reflectance: (ngeom,) of every geom.
      offset_mm: added to the distance in mm.
      out: (S,) the irradiances.
    """
    n_sensors, n_rays = hit_geom.shape
    for s in range(n_sensors):
        total = 0.0
        for r in range(n_rays):
            g = hit_geom[s, r]
            if g >= 0:
                total += weights[s, r] * reflectance[g] * hit_cos[s, r] \
                    / max(hit_dist[s, r] * 1000.0 + offset_mm, 1.0) ** 2
        out[s] = total
