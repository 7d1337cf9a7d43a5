<!--
  One seed of Martinoli and Mondada's clustering experiments: a cylinder 16 mm across and 25 mm tall.
  Origin at the middle of its bottom face, so placing it at z = 0 stands it on the floor. It collides with
  the world (bit 1) and with arena walls (bit 4, which the Khepera's gripper ignores).
-->
<mujoco model="seed">
  <compiler angle="radian"/>

  <default>
    <default class="seed">
      <geom type="cylinder" contype="1" conaffinity="5" condim="6" friction="0.3 0.005 0.00025" priority="1" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <asset>
    <material name="seed_wood" rgba="0.82 0.62 0.36 1"/>
  </asset>

  <worldbody>
    <body name="seed" childclass="seed">
      <freejoint name="root"/>
      <geom name="seed" size="0.008 0.0125" pos="0 0 0.0125" mass="0.003" material="seed_wood"/>
    </body>
  </worldbody>
</mujoco>
