<!--
  Khepera I miniature robot with its Gripper turret (K-Team).
  Frame: x forward, y left, z up; origin on the floor under the middle of the wheel axle.
  Every figure is sourced or marked as a choice in models/README.md (the model card).
-->
<mujoco model="khepera">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>

  <option integrator="implicitfast" cone="elliptic" impratio="100"/>

  <custom>
    <!-- The model's version (models/CHANGELOG.md); runs record it. -->
    <text name="model_version" data="0.1.6"/>
  </custom>

  <default>
    <default class="khepera">
      <joint damping="1e-5" armature="1e-7"/>
      <geom solref="0.01 1" solimp="0.95 0.99 0.001"/>
      <site group="5" rgba="1 0.3 0.3 1" size="0.001"/>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" rgba="0.4 0.6 0.9 0.5" density="0"/>
        <!-- The body collides with the world and seeds (bit 1), other robots (bit 2) and arena walls (bit 4);
             not with its own parts. -->
        <default class="body_collision">
          <geom type="cylinder" contype="2" conaffinity="7" friction="0.3 0.005 0.0001"/>
        </default>
        <!-- Wheels, skids and fingers touch the world (bit 1), never another robot nor an arena wall (bit 4):
             the raised gripper reaches over a wall as it would over a low one. Their priority makes
             their own friction count in a contact (MuJoCo otherwise takes the larger of the two). -->
        <!-- The tyre is an O-ring: its contact is a thin line, so the collision cylinder is 0.6 mm wide
             (a wider one scrubs when turning in place and turns 5 % slow). -->
        <default class="wheel_collision">
          <geom type="cylinder" contype="0" conaffinity="1" friction="1.0 0.005 0.0001" condim="3" priority="1"/>
        </default>
        <!-- Teflon skids, 0.5 mm above the floor so that the robot rests on its wheels and one skid;
             frictionless (condim 1): with friction they set off a pitch oscillation at 4 ms steps. -->
        <default class="skid_collision">
          <geom type="sphere" contype="0" conaffinity="1" condim="1" priority="1"/>
        </default>
        <!-- Pad contacts in MuJoCo's direct format: the stiffness of a 10 ms time constant (1/0.01^2) and
             damping 300 /s, 1.5 times what a 10 ms time constant gives. Friction has no position term; the
             damping alone pulls the slip of a held seed back to zero, and while the robot turns it works
             against the bias of the contact acceleration MuJoCo leaves out (J-dot v). So a seed creeps out
             of turning fingers a third as fast as with 200 /s. 300 /s keeps damping x timestep at 1.5,
             under the 2 at which the contact goes unstable (it does at 400 /s and 5 ms steps). -->
        <default class="finger_pad">
          <geom type="box" contype="0" conaffinity="1" condim="4" friction="1.0 0.02 0.0001" priority="2"
            solref="-10000 -300" solimp="0.95 0.99 0.001"/>
        </default>
        <!-- Seen by other robots' IR sensors only: no contact at all. -->
        <default class="ir_reflector">
          <geom type="cylinder" contype="0" conaffinity="0"/>
        </default>
      </default>
      <!-- Camera rangefinders: one ray per pixel makes the sensor's lobe (fovy and resolution). -->
      <default class="ir_sensor">
        <camera fovy="35" resolution="9 3"/>
      </default>
      <default class="wheel_motor">
        <velocity kv="0.002" forcerange="-0.0006 0.0006" ctrlrange="-140 140"/>
      </default>
      <default class="finger_servo">
        <position kp="60" dampratio="1" forcerange="-0.4 0.4" ctrlrange="0.002 0.025" timeconst="0.3"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="black_plastic" rgba="0.08 0.08 0.09 1"/>
    <material name="circuit_board" rgba="0.10 0.45 0.20 1"/>
    <material name="turret_grey" rgba="0.30 0.30 0.32 1"/>
    <material name="band_silver" rgba="0.85 0.85 0.88 1"/>
    <material name="rubber" rgba="0.15 0.15 0.15 1"/>
    <material name="anodised_blue" rgba="0.16 0.30 0.66 1"/>
    <material name="finger_pad" rgba="0.50 0.10 0.09 1"/>
    <material name="ir_window" rgba="0.02 0.02 0.02 1"/>
    <mesh name="base_shell" file="base_shell.stl"/>
    <mesh name="turret" file="turret.stl"/>
    <mesh name="reflecting_band" file="reflecting_band.stl"/>
    <mesh name="wheel" file="wheel.stl"/>
    <mesh name="arm" file="arm.stl"/>
    <mesh name="left_finger" file="left_finger.stl"/>
    <mesh name="right_finger" file="right_finger.stl"/>
  </asset>

  <worldbody>
    <body name="khepera" childclass="khepera">
      <freejoint name="root"/>
      <!-- Base and turret housing in one collision cylinder, 55 mm across, floor clearance 3 mm, top 45 mm. -->
      <geom name="body" class="body_collision" size="0.0275 0.021" pos="0 0 0.024" mass="0.085"/>
      <geom name="reflecting_band" class="ir_reflector" size="0.028 0.010" pos="0 0 0.015"/>
      <geom name="front_skid" class="skid_collision" size="0.003" pos="0.020 0 0.0035"/>
      <geom name="back_skid" class="skid_collision" size="0.003" pos="-0.020 0 0.0035"/>
      <geom name="base_shell_visual" class="visual" mesh="base_shell" material="black_plastic"/>
      <geom name="turret_visual" class="visual" mesh="turret" material="turret_grey"/>
      <geom name="reflecting_band_visual" class="visual" mesh="reflecting_band" material="band_silver"/>

      <!-- IR proximity sensors: reference positions, 14.5 mm high, aimed along the measured peak headings.
           Cameras look along their -z: xyaxes = "sin(h) -cos(h) 0  0 0 1" for heading h. -->
      <camera name="ir_0" class="ir_sensor" pos="0.012 0.0245 0.0145" xyaxes="0.9397 -0.3420 0 0 0 1"/>
      <camera name="ir_1" class="ir_sensor" pos="0.021 0.0185 0.0145" xyaxes="0.6820 -0.7314 0 0 0 1"/>
      <camera name="ir_2" class="ir_sensor" pos="0.027 0.0075 0.0145" xyaxes="0.1219 -0.9925 0 0 0 1"/>
      <camera name="ir_3" class="ir_sensor" pos="0.027 -0.0075 0.0145" xyaxes="-0.2588 -0.9659 0 0 0 1"/>
      <camera name="ir_4" class="ir_sensor" pos="0.021 -0.0185 0.0145" xyaxes="-0.7071 -0.7071 0 0 0 1"/>
      <camera name="ir_5" class="ir_sensor" pos="0.012 -0.0245 0.0145" xyaxes="-0.9703 -0.2419 0 0 0 1"/>
      <camera name="ir_6" class="ir_sensor" pos="-0.026 -0.009 0.0145" xyaxes="-0.1736 0.9848 0 0 0 1"/>
      <camera name="ir_7" class="ir_sensor" pos="-0.026 0.009 0.0145" xyaxes="0.2419 0.9703 0 0 0 1"/>

      <body name="left_wheel" pos="0 0.0265 0.00765">
        <joint name="left_wheel" type="hinge" axis="0 1 0"/>
        <geom name="left_wheel" class="wheel_collision" size="0.00765 0.0003" quat="0.7071068 0.7071068 0 0"
          mass="0.003"/>
        <geom class="visual" mesh="wheel" material="rubber"/>
      </body>
      <body name="right_wheel" pos="0 -0.0265 0.00765">
        <joint name="right_wheel" type="hinge" axis="0 1 0"/>
        <geom name="right_wheel" class="wheel_collision" size="0.00765 0.0003" quat="0.7071068 0.7071068 0 0"
          mass="0.003"/>
        <geom class="visual" mesh="wheel" material="rubber"/>
      </body>

      <!-- Gripper arm: hinge on the turret, 0 rad = arm down (position 255), positive lifts the fingers. -->
      <body name="gripper_arm" pos="0.015 0 0.045">
        <joint name="arm_lift" type="hinge" axis="0 -1 0" range="0 3.49066"/>
        <inertial pos="0.020 0 -0.012" mass="0.012" diaginertia="2e-6 2e-6 2e-6"/>
        <geom name="arm_visual" class="visual" mesh="arm" material="anodised_blue"/>
        <body name="left_finger" pos="0.030 0 -0.022">
          <joint name="left_finger" type="slide" axis="0 1 0" range="0.002 0.025"/>
          <geom name="left_finger_pad" class="finger_pad" size="0.005 0.0015 0.010" pos="0 0.0015 -0.010"
            mass="0.003"/>
          <!-- Optical barrier: a beam across the gap, 3 mm behind the pads' middle: a seed coming in cuts
               it when its centre is at the pads' front third, and a seed held between them always cuts it.
               It starts 1.5 mm inside this pad (its own body is invisible to it), so that an object
               pressed against the pad is seen too. -->
          <site name="gripper_barrier" pos="-0.003 0.0015 -0.011" zaxis="0 -1 0"/>
          <geom class="visual" mesh="left_finger" material="finger_pad"/>
        </body>
        <body name="right_finger" pos="0.030 0 -0.022">
          <joint name="right_finger" type="slide" axis="0 -1 0" range="0.002 0.025"/>
          <geom name="right_finger_pad" class="finger_pad" size="0.005 0.0015 0.010" pos="0 -0.0015 -0.010"
            mass="0.003"/>
          <geom class="visual" mesh="right_finger" material="finger_pad"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel_motor" joint="left_wheel"/>
    <velocity name="right_wheel" class="wheel_motor" joint="right_wheel"/>
    <position name="arm_lift" class="khepera" joint="arm_lift" kp="0.6" dampratio="1" forcerange="-0.03 0.03"
      ctrlrange="0 3.49066" timeconst="0.25"/>
    <position name="left_finger" class="finger_servo" joint="left_finger"/>
    <position name="right_finger" class="finger_servo" joint="right_finger"/>
  </actuator>

  <!-- How a Khepera starts an experiment: arm up (position 180: (255 - 180) x 0.784 degrees), fingers open.
       The arm's and the fingers' servos are filtered, so their activations (act) start at their targets
       (ctrl) too: with act at 0 the filter would pull the fingers shut for the first tenths of a second. -->
  <keyframe>
    <key name="home" qpos="0 0 0 1 0 0 0  0 0  1.0262536002  0.025 0.025" ctrl="0 0 1.0262536002 0.025 0.025"
      act="1.0262536002 0.025 0.025"/>
  </keyframe>

  <sensor>
    <jointpos name="left_wheel_angle" joint="left_wheel"/>
    <jointpos name="right_wheel_angle" joint="right_wheel"/>
    <jointpos name="arm_angle" joint="arm_lift"/>
    <jointpos name="left_finger_opening" joint="left_finger"/>
    <jointpos name="right_finger_opening" joint="right_finger"/>
    <rangefinder name="gripper_barrier" site="gripper_barrier"/>
    <!-- Plain-MuJoCo IR distances, recomputed every 20 ms like the real sensors. -->
    <rangefinder name="ir_0" camera="ir_0" nsample="1" interval="0.02"/>
    <rangefinder name="ir_1" camera="ir_1" nsample="1" interval="0.02"/>
    <rangefinder name="ir_2" camera="ir_2" nsample="1" interval="0.02"/>
    <rangefinder name="ir_3" camera="ir_3" nsample="1" interval="0.02"/>
    <rangefinder name="ir_4" camera="ir_4" nsample="1" interval="0.02"/>
    <rangefinder name="ir_5" camera="ir_5" nsample="1" interval="0.02"/>
    <rangefinder name="ir_6" camera="ir_6" nsample="1" interval="0.02"/>
    <rangefinder name="ir_7" camera="ir_7" nsample="1" interval="0.02"/>
  </sensor>
</mujoco>
