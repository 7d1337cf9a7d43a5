"""Casting the IR sensors' rays against a world's primitive geoms, compiled with numba.

``mujoco.mj_multiRay`` casts the rays of one origin per call, and its fixed cost per call (about 8 us
here, for the bounding angles of every geom) outweighs the rays themselves when each of 24 sensors casts
27 rays every 20 ms. ``cast`` does every sensor of every robot in one call: for each sensor it keeps the
geoms whose bounding sphere comes within ``cutoff`` of its origin (the rule ``mj_multiRay`` applies; planes
are always kept), then intersects each ray with them analytically and reports the nearest hit, its
distance and the cosine of its incidence. The geoms are tried in the order of a lower bound on their
distance from the sensor (exact for a box, so for a wall), and a ray stops trying once the next bound
lies beyond its nearest hit: most rays then never try the three walls they do not meet first. They are
tried geom by geom, each against all of a sensor's rays, so that what a geom needs (its kind, its pose,
the sensor's origin in its frame) is worked out once a sensor rather than once a ray; a ray still tries
its geoms in the same order and keeps the first nearest hit, so the hits are those of going ray by ray.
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
def _hit(kind, s0, s1, s2, px, py, pz, vx, vy, vz):
    """Distance along the ray p + x v (geom frame, v a unit vector) to a geom of sizes s0, s1, s2, or -1,
    and the surface normal there (geom frame): (x, nx, ny, nz).

    Scalars in and out: arrays passed to a call numba does not inline are reference-counted at every call.
    """
    if kind == PLANE:
        if vz > -_EPS:
            return -1.0, 0.0, 0.0, 0.0
        x = -pz / vz
        if x < 0 or (s0 > 0 and abs(px + x * vx) > s0) or (s1 > 0 and abs(py + x * vy) > s1):
            return -1.0, 0.0, 0.0, 0.0
        return x, 0.0, 0.0, 1.0
    if kind == SPHERE:
        x = _nearest_root(1.0, px * vx + py * vy + pz * vz, px * px + py * py + pz * pz - s0 * s0)
        if x < 0:
            return -1.0, 0.0, 0.0, 0.0
        return x, (px + x * vx) / s0, (py + x * vy) / s0, (pz + x * vz) / s0
    if kind == ELLIPSOID:  # (p + x v)' S (p + x v) = 1 with S = diag(1 / size^2)
        i0, i1, i2 = 1.0 / (s0 * s0), 1.0 / (s1 * s1), 1.0 / (s2 * s2)
        x = _nearest_root(i0 * vx * vx + i1 * vy * vy + i2 * vz * vz,
                          i0 * vx * px + i1 * vy * py + i2 * vz * pz,
                          i0 * px * px + i1 * py * py + i2 * pz * pz - 1.0)
        if x < 0:
            return -1.0, 0.0, 0.0, 0.0
        # the normal is the gradient S (p + x v), normalised
        nx, ny, nz = i0 * (px + x * vx), i1 * (py + x * vy), i2 * (pz + x * vz)
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        return x, nx / length, ny / length, nz / length
    if kind == BOX:
        # From outside, a ray's first hit is where it enters, on a face turned towards its origin: on an axis
        # whose slab holds the origin both faces are exits, on the others only the near face can be an
        # entry. So only those faces are tried; from inside, every face (the nearest is where it leaves).
        half, p, v = (s0, s1, s2), (px, py, pz), (vx, vy, vz)
        outside = (abs(px) > s0, abs(py) > s1, abs(pz) > s2)
        inside = not (outside[0] or outside[1] or outside[2])
        best, n_axis, n_side = -1.0, 0, 0.0
        for axis in range(3):
            if abs(v[axis]) <= _EPS or not (inside or outside[axis]):
                continue
            j, k = (axis + 1) % 3, (axis + 2) % 3
            for side in (-1.0, 1.0):
                if not (inside or side * p[axis] > 0):
                    continue
                x = (side * half[axis] - p[axis]) / v[axis]
                if x >= 0 and (best < 0 or x < best) and abs(p[j] + x * v[j]) <= half[j] \
                        and abs(p[k] + x * v[k]) <= half[k]:
                    best, n_axis, n_side = x, axis, side
        if best < 0:
            return -1.0, 0.0, 0.0, 0.0
        return best, n_side * (n_axis == 0), n_side * (n_axis == 1), n_side * (n_axis == 2)
    # cylinder and capsule (radius s0, half-length s1 along z): the round side first
    best, nx, ny, nz = -1.0, 0.0, 0.0, 0.0
    a = vx * vx + vy * vy
    if a > _EPS:
        x = _nearest_root(a, vx * px + vy * py, px * px + py * py - s0 * s0)
        if x >= 0 and abs(pz + x * vz) <= s1:
            best, nx, ny, nz = x, (px + x * vx) / s0, (py + x * vy) / s0, 0.0
    if kind == CYLINDER:
        if abs(vz) > _EPS:
            for side in (-1.0, 1.0):
                x = (side * s1 - pz) / vz
                if x >= 0 and (best < 0 or x < best):
                    qx, qy = px + x * vx, py + x * vy
                    if qx * qx + qy * qy <= s0 * s0:
                        best, nx, ny, nz = x, 0.0, 0.0, side
        return best, nx, ny, nz
    for side in (-1.0, 1.0):  # capsule: the hemispheres at its ends
        cz = pz - side * s1
        x = _nearest_root(1.0, px * vx + py * vy + cz * vz, px * px + py * py + cz * cz - s0 * s0)
        if x >= 0 and side * (pz + x * vz) >= s1 and (best < 0 or x < best):
            best, nx, ny, nz = x, (px + x * vx) / s0, (py + x * vy) / s0, (cz + x * vz) / s0
    return best, nx, ny, nz


@numba.njit(cache=True, nogil=True)
def _distance_bound(kind, s0, s1, s2, rbound, dx, dy, dz, xmat):
    """A lower bound on the distance from a ray's origin to any point of a geom, the origin at (dx, dy, dz)
    from the geom's centre in the world frame: the exact distance for a box (a wall), the distance to the
    bounding sphere otherwise."""
    if kind == BOX:
        gap = 0.0
        for k, half in ((0, s0), (1, s1), (2, s2)):
            out = abs(xmat[k] * dx + xmat[3 + k] * dy + xmat[6 + k] * dz) - half
            if out > 0:
                gap += out * out
        return np.sqrt(gap)
    return max(0.0, np.sqrt(dx * dx + dy * dy + dz * dz) - rbound)


@numba.njit(cache=True, nogil=True)
def cast(cams, cam_xpos, cam_xmat, local_directions, sensor_robot, geoms, kind, size, rbound, owner, xpos, xmat,
         cutoff, out_dirs, out_geom, out_dist, out_cos):
    """Cast every sensor's rays; nearest hit per ray.

    Args:
      cams: (S,) the sensors' camera ids; cam_xpos (ncam, 3) and cam_xmat (ncam, 9) are the world's.
      local_directions: (S, N, 3) unit ray directions in each sensor's camera frame.
      sensor_robot: (S,) the robot each sensor belongs to; a robot's sensors are best kept together.
      geoms: (G,) ids of the geoms the rays may hit; kind, size (G, 3), rbound and owner (-1 for none)
        are theirs, in the same order.
      xpos, xmat: the world's ``data.geom_xpos`` (ngeom, 3) and ``data.geom_xmat`` (ngeom, 9).
      cutoff: geoms whose bounding sphere lies farther than this (m) from a sensor are not tried; planes
        always are. This is ``mj_multiRay``'s rule, so a hit can lie beyond it (on a long wall, say).
      out_dirs: (S, N, 3) output: the ray directions in the world frame.
      out_geom, out_dist, out_cos: (S, N) outputs: geom id (-1 for a miss), distance (-1 for a miss) and
        the absolute cosine between the ray and the surface normal.

    Two cullings that change no hit: the geoms are first kept for a run of sensors of one robot at once
    (within ``cutoff`` of a sphere round their origins), then for each sensor only those whose bounding
    sphere meets the cone round the sensor's axis that holds all its rays.
    """
    n_sensors, n_rays = out_geom.shape
    n_geoms = geoms.shape[0]
    group = np.empty(n_geoms, dtype=np.int64)  # the geoms a run of sensors of one robot may see
    near = np.empty(n_geoms, dtype=np.int64)  # the geoms a sensor tries, nearest bound first
    lower = np.empty(n_geoms)  # their bounds
    first = 0
    while first < n_sensors:
        robot = sensor_robot[first]
        last = first
        while last + 1 < n_sensors and sensor_robot[last + 1] == robot:
            last += 1
        gx = gy = gz = 0.0
        for s in range(first, last + 1):
            cam = cams[s]
            gx += cam_xpos[cam, 0]
            gy += cam_xpos[cam, 1]
            gz += cam_xpos[cam, 2]
        gx, gy, gz = gx / (last - first + 1), gy / (last - first + 1), gz / (last - first + 1)
        spread = 0.0
        for s in range(first, last + 1):
            cam = cams[s]
            spread = max(spread, np.sqrt((cam_xpos[cam, 0] - gx) ** 2 + (cam_xpos[cam, 1] - gy) ** 2
                                         + (cam_xpos[cam, 2] - gz) ** 2))
        n_group = np.int64(0)  # from a literal 0, numba compiles _cast_sensor twice: 3.5 s more of a first run
        for i in range(n_geoms):
            if owner[i] == robot:
                continue
            if kind[i] != PLANE:
                g = geoms[i]
                reach = cutoff + rbound[i] + spread + 1e-9
                if (xpos[g, 0] - gx) ** 2 + (xpos[g, 1] - gy) ** 2 + (xpos[g, 2] - gz) ** 2 > reach * reach:
                    continue
            group[n_group] = i
            n_group += 1
        for s in range(first, last + 1):
            _cast_sensor(s, cams[s], cam_xpos, cam_xmat, local_directions, group, n_group, geoms, kind, size,
                         rbound, xpos, xmat, cutoff, near, lower, out_dirs, out_geom, out_dist, out_cos)
        first = last + 1


@numba.njit(cache=True, nogil=True)
def _cast_sensor(s, cam, cam_xpos, cam_xmat, local_directions, group, n_group, geoms, kind, size, rbound, xpos,
                 xmat, cutoff, near, lower, out_dirs, out_geom, out_dist, out_cos):
    n_rays = out_geom.shape[1]
    ox, oy, oz = cam_xpos[cam, 0], cam_xpos[cam, 1], cam_xpos[cam, 2]
    cos_cone = 1.0  # the cone round the axis that holds every ray
    for r in range(n_rays):
        for k in range(3):
            out_dirs[s, r, k] = (local_directions[s, r, 0] * cam_xmat[cam, 3 * k]
                                 + local_directions[s, r, 1] * cam_xmat[cam, 3 * k + 1]
                                 + local_directions[s, r, 2] * cam_xmat[cam, 3 * k + 2])
        cos_cone = min(cos_cone, -local_directions[s, r, 2])
    cos_cone = max(-1.0, cos_cone - 1e-9)
    sin_cone = np.sqrt(max(0.0, 1.0 - cos_cone * cos_cone))
    ax, ay, az = -cam_xmat[cam, 2], -cam_xmat[cam, 5], -cam_xmat[cam, 8]  # the camera looks along its -z
    count = 0
    for j in range(n_group):
        i = group[j]
        bound = 0.0
        if kind[i] != PLANE:
            g = geoms[i]
            dx, dy, dz = xpos[g, 0] - ox, xpos[g, 1] - oy, xpos[g, 2] - oz
            reach = cutoff + rbound[i]
            distance2 = dx * dx + dy * dy + dz * dz
            if distance2 > reach * reach:
                continue
            rb = rbound[i]
            along = dx * ax + dy * ay + dz * az
            if distance2 > rb * rb and along < np.sqrt(distance2) * cos_cone:
                # the centre lies outside the cone, at phi > theta from its axis, and the origin outside the
                # bounding sphere: the sphere meets the cone only within rb of its surface
                across = np.sqrt(max(0.0, distance2 - along * along))
                if along * cos_cone + across * sin_cone < 0.0:
                    continue  # phi - theta beyond a right angle: the cone's nearest point is the origin
                if across * cos_cone - along * sin_cone > rb + 1e-9:
                    continue  # L sin(phi - theta), the distance to the cone's surface, beyond rb
            bound = _distance_bound(kind[i], size[i, 0], size[i, 1], size[i, 2], rb, dx, dy, dz, xmat[g])
        k = count  # insertion sort: the geoms in the order of their bounds
        while k > 0 and lower[k - 1] > bound:
            near[k], lower[k] = near[k - 1], lower[k - 1]
            k -= 1
        near[k], lower[k] = i, bound
        count += 1
    for r in range(n_rays):
        out_geom[s, r] = -1
        out_dist[s, r] = -1.0
        out_cos[s, r] = 0.0
    # geom by geom, nearest bound first, each against all the rays (see the module's docstring)
    for c in range(count):
        bound = lower[c]
        wanted = False  # whether a ray's nearest hit so far lies beyond this geom's bound (or it has none)
        for r in range(n_rays):
            if out_dist[s, r] < 0 or bound <= out_dist[s, r]:
                wanted = True
                break
        if not wanted:
            break  # nor any geom after it: their bounds are larger still
        i = near[c]
        g = geoms[i]
        kind_i, rb = kind[i], rbound[i]
        s0, s1, s2 = size[i, 0], size[i, 1], size[i, 2]
        dx, dy, dz = ox - xpos[g, 0], oy - xpos[g, 1], oz - xpos[g, 2]
        distance2 = dx * dx + dy * dy + dz * dz
        # into the geom's frame: R^T (o - pos) here, R^T v for each ray below
        px = xmat[g, 0] * dx + xmat[g, 3] * dy + xmat[g, 6] * dz
        py = xmat[g, 1] * dx + xmat[g, 4] * dy + xmat[g, 7] * dz
        pz = xmat[g, 2] * dx + xmat[g, 5] * dy + xmat[g, 8] * dz
        for r in range(n_rays):
            best = out_dist[s, r]
            if best >= 0 and bound > best:
                continue
            vx, vy, vz = out_dirs[s, r, 0], out_dirs[s, r, 1], out_dirs[s, r, 2]
            if kind_i != PLANE:  # the ray must pass through the bounding sphere, ahead of its origin
                along = -(dx * vx + dy * vy + dz * vz)
                if distance2 - along * along > rb * rb or along < -rb or (best >= 0 and along - rb > best):
                    continue
            ux = xmat[g, 0] * vx + xmat[g, 3] * vy + xmat[g, 6] * vz
            uy = xmat[g, 1] * vx + xmat[g, 4] * vy + xmat[g, 7] * vz
            uz = xmat[g, 2] * vx + xmat[g, 5] * vy + xmat[g, 8] * vz
            x, nx, ny, nz = _hit(kind_i, s0, s1, s2, px, py, pz, ux, uy, uz)
            if x >= 0 and (best < 0 or x < best):
                out_geom[s, r] = g
                out_dist[s, r] = x
                out_cos[s, r] = abs(nx * ux + ny * uy + nz * uz)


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


@numba.njit(cache=True, nogil=True)
def counts(irradiances, gains, scale, threshold, noise, out):
    """IR counts from irradiances: clip(rint(clip(scale (gain E - threshold), 0, 1023) + noise), 0, 1023).

    Args:
      irradiances, gains: (S,); noise: (S,) counts to add, or an empty array for none; out: (S,) integers.
    """
    for s in range(irradiances.shape[0]):
        signal = min(max(scale * (gains[s] * irradiances[s] - threshold), 0.0), 1023.0)
        if noise.shape[0]:
            signal += noise[s]
        out[s] = int(min(max(np.rint(signal), 0.0), 1023.0))


@numba.njit(cache=True, nogil=True)
def read(cams, cam_xpos, cam_xmat, local_directions, sensor_robot, geoms, kind, size, rbound, owner, xpos, xmat,
         cutoff, out_dirs, out_geom, out_dist, out_cos, weights, reflectance, offset_mm, irradiances, gains, scale,
         threshold, noise, out):
    """``cast``, ``irradiance`` and ``counts`` in one call (one dispatch from Python a tick)."""
    cast(cams, cam_xpos, cam_xmat, local_directions, sensor_robot, geoms, kind, size, rbound, owner, xpos, xmat,
         cutoff, out_dirs, out_geom, out_dist, out_cos)
    irradiance(out_geom, out_dist, out_cos, weights, reflectance, offset_mm, irradiances)
    counts(irradiances, gains, scale, threshold, noise, out)
