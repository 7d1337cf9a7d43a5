"""The Khepera-units interface to one simulated robot (``controllers.api.Khepera``).

Reads come from the robot's simulated sensors only: the IR counts computed by ``mjsim.ir`` at the sensing
rate, the wheel, arm and finger joint sensors, and the optical barrier rangefinder of ``khepera.xml``
(``barrier_reading``, cast when it is read). Commands go to the robot's actuators, converted from Khepera
units in ``mjsim.units``.

By default both go straight to the world's ``MjData``. ``mjsim.Simulation`` hands every robot instead a
copy of the world frozen at the last sensing instant and a buffer for its commands, which it applies at
the start of the next tick: so the physics can move the world on while the controllers decide.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers import api
from mjsim import units

MAX_SPEED = units.MAX_SPEED
BARRIER_MARGIN = 0.0005  # m: the beam counts as cut when it stops this much short of the far pad


def barrier_reading(model: mujoco.MjModel, data: mujoco.MjData, site: int) -> float:
    """What a rangefinder sensor on ``site`` reads in ``data``'s poses: the distance (m) along the site's +z
    to the first geom it meets, or -1 for none.

    This is the ray MuJoCo casts for the sensor (``mj_ray`` from the site's position and z axis, every geom
    group, static geoms included, the site's own body left out), on the poses of ``data``'s last
    kinematics: given the poses a step computed, it reads what the sensor read in that step, bit for bit.
    The world deletes the sensor itself (``mjsim.world``), which the physics would compute at every step.
    """
    axis = data.site_xmat[site].reshape(3, 3)[:, 2]
    return mujoco.mj_ray(model, data, data.site_xpos[site], axis, None, 1, int(model.site_bodyid[site]), None)


class Khepera(api.Khepera):
    """One robot of a world, in Khepera units (``controllers.api.Khepera``, whose docstrings its methods
    carry); ``proximity`` returns what was last written by ``set_proximity``.

    Args:
      world: the built world.
      index: which of its robots.
      frame: the ``MjData`` the robot's sensors are read from: its ``sensordata`` for the joint sensors,
        its ``site_xpos``, ``site_xmat``, ``geom_xpos`` and ``geom_xmat`` for the barrier's ray (a copy
        frozen at the sensing instant, say); by default the world's own.
      ctrl: the array its commands are written to, laid out as ``MjData.ctrl``; by default the world's own.
    """

    def __init__(self, world, index: int, frame: mujoco.MjData | None = None, ctrl: np.ndarray | None = None):
        self.world = world
        self.index = index
        self._frame = world.data if frame is None else frame
        self._sensordata = self._frame.sensordata
        self._frozen = frame is not None
        self._encoders = None
        self._barrier_cut = None
        self._ctrl = world.data.ctrl if ctrl is None else ctrl
        model, prefix = world.model, world.robot_prefixes[index]
        self.prefix = prefix
        self.units = units.KheperaUnits(wheel_radius=float(model.geom(prefix + "left_wheel").size[0]))

        def actuator(name):
            return model.actuator(prefix + name).id

        def sensor(name):
            return int(model.sensor_adr[model.sensor(prefix + name).id])

        self._wheels = [actuator("left_wheel"), actuator("right_wheel")]
        self._arm = actuator("arm_lift")
        self._fingers = [actuator("left_finger"), actuator("right_finger")]
        self._wheel_angles = [sensor("left_wheel_angle"), sensor("right_wheel_angle")]
        self._arm_angle = sensor("arm_angle")
        self._finger_openings = [sensor("left_finger_opening"), sensor("right_finger_opening")]
        self._barrier = model.site(prefix + "gripper_barrier").id
        # the beam starts inside the left pad, this far behind its inner face
        self._barrier_start = abs(float(model.site_pos[self._barrier][1]))
        finger_range = model.actuator_ctrlrange[self._fingers[0]]
        self._finger_open, self._finger_closed = float(finger_range[1]), float(finger_range[0])
        self._finger_middle = float(np.mean(finger_range))
        self._proximity = (0,) * api.N_PROXIMITY
        self.set_arm_position(self.arm_position())  # hold the arm where the world put it
        self.set_fingers(self.fingers_closed())

    # Sensing -----------------------------------------------------------------------------------------
    def set_proximity(self, counts) -> None:
        """Called by the simulation at the sensing rate with this robot's 8 counts: a new sensing cycle."""
        self._proximity = tuple(counts)
        self._encoders = None
        self._barrier_cut = None

    def proximity(self) -> tuple[int, ...]:
        return self._proximity

    def encoders(self) -> tuple[int, int]:
        if self._encoders is not None:
            return self._encoders
        data, to_pulses = self._sensordata, self.units.wheel_angle_to_pulses
        counts = (to_pulses(data[self._wheel_angles[0]]), to_pulses(data[self._wheel_angles[1]]))
        if self._frozen:  # the sensors read a copy that changes only at the next sensing cycle
            self._encoders = counts
        return counts

    def arm_position(self) -> int:
        return units.arm_angle_to_position(float(self._sensordata[self._arm_angle]))

    # The reads and commands below take two or three numbers each, every tick for every robot: plain
    # arithmetic on them costs a fraction of numpy's calls on arrays of two, for the same values.
    def fingers_closed(self) -> bool:
        data, (left, right) = self._sensordata, self._finger_openings
        return bool((data[left] + data[right]) / 2 < self._finger_middle)

    def object_in_gripper(self) -> bool:
        # the beam from one pad reaches something nearer than the other pad
        if self._barrier_cut is not None:
            return self._barrier_cut
        data, (left, right) = self._sensordata, self._finger_openings
        far_pad = float(data[left] + data[right]) + self._barrier_start
        distance = barrier_reading(self.world.model, self._frame, self._barrier)
        cut = 0.0 <= distance < far_pad - BARRIER_MARGIN
        if self._frozen:
            self._barrier_cut = cut
        return cut

    # Commands ----------------------------------------------------------------------------------------
    def set_speed(self, left: int, right: int) -> None:
        left = max(-MAX_SPEED, min(MAX_SPEED, int(round(left))))
        right = max(-MAX_SPEED, min(MAX_SPEED, int(round(right))))
        ctrl = self._ctrl
        ctrl[self._wheels[0]] = self.units.speed_to_wheel_rate(left)
        ctrl[self._wheels[1]] = self.units.speed_to_wheel_rate(right)

    def set_arm_position(self, position: int) -> None:
        position = int(min(units.ARM_DOWN, max(units.ARM_MIN, round(position))))
        self._ctrl[self._arm] = units.arm_position_to_angle(position)

    def set_fingers(self, closed: bool) -> None:
        target = self._finger_closed if closed else self._finger_open
        for finger in self._fingers:
            self._ctrl[finger] = target


def _protocol_docstrings(cls: type, protocol: type) -> None:
    """Give ``cls``'s methods that have none the docstrings of ``protocol``'s: one text, two places."""
    for name, method in vars(protocol).items():
        mine = vars(cls).get(name)
        if callable(mine) and not mine.__doc__ and getattr(method, "__doc__", None):
            mine.__doc__ = method.__doc__


_protocol_docstrings(Khepera, api.Khepera)
