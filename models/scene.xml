<!-- One Khepera and a few seeds in the paper's 80 x 80 cm walled arena. -->
<mujoco model="khepera scene">
  <include file="khepera.xml"/>

  <option timestep="0.005">
    <flag sleep="enable"/>
  </option>

  <statistic center="0 0 0.05" extent="0.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-35" offwidth="1280" offheight="960"/>
    <quality shadowsize="0" offsamples="0"/>
  </visual>

  <default>
    <default class="arena_wall">
      <geom type="box" rgba="0.92 0.92 0.90 1" contype="4" conaffinity="4"/>
    </default>
    <!-- The seed of seed.xml (tests/test_models.py holds the two alike). -->
    <default class="scene_seed">
      <geom type="cylinder" size="0.008 0.0125" mass="0.003" rgba="0.82 0.62 0.36 1" contype="1" conaffinity="5"
        condim="6" friction="0.3 0.005 0.00025" priority="1" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <asset>
    <texture type="2d" name="floor" builtin="checker" mark="edge" rgb1="0.55 0.55 0.52" rgb2="0.50 0.50 0.47"
      markrgb="0.4 0.4 0.4" width="300" height="300"/>
    <material name="floor" texture="floor" texuniform="true" texrepeat="10 10"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="floor"/>
    <!-- The walls of the worlds mjsim builds (tests/test_models.py holds them alike): 1 cm thick, 8 cm high. -->
    <geom name="wall_north" class="arena_wall" size="0.41 0.005 0.04" pos="0 0.405 0.04"/>
    <geom name="wall_south" class="arena_wall" size="0.41 0.005 0.04" pos="0 -0.405 0.04"/>
    <geom name="wall_east" class="arena_wall" size="0.005 0.41 0.04" pos="0.405 0 0.04"/>
    <geom name="wall_west" class="arena_wall" size="0.005 0.41 0.04" pos="-0.405 0 0.04"/>
    <body name="seed_0" pos="0.12 0.0 0">
      <freejoint/>
      <geom class="scene_seed" pos="0 0 0.0125"/>
    </body>
    <body name="seed_1" pos="0.2 0.15 0">
      <freejoint/>
      <geom class="scene_seed" pos="0 0 0.0125"/>
    </body>
    <body name="seed_2" pos="-0.15 0.22 0">
      <freejoint/>
      <geom class="scene_seed" pos="0 0 0.0125"/>
    </body>
    <body name="seed_3" pos="-0.25 -0.2 0">
      <freejoint/>
      <geom class="scene_seed" pos="0 0 0.0125"/>
    </body>
  </worldbody>
</mujoco>
