<!-- Markov Stag Hunt field (SPEC 2.2): a 50 x 50 m plane, x and y from 0 to 50.
     The sites `stag` and `berries` and their markers are moved to the configured positions when
     the game builds the model (altruism_mj.games.stag_hunt.build_model); the positions written
     here are the defaults. Agents are attached at spawn_<agent> by altruism_mj.scene; the game
     places them anywhere on reset. Nothing collides: contacts are disabled for the whole scene. -->
<mujoco model="stag_field">
  <option timestep="0.05" integrator="implicitfast">
    <flag contact="disable"/>
  </option>
  <size memory="256K"/>
  <statistic center="25 25 0" extent="60"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0"/>
  </visual>
  <asset>
    <texture name="sky_texture" type="skybox" builtin="gradient" rgb1="0.62 0.78 0.95" rgb2="0.25 0.35 0.55" width="512" height="512"/>
    <texture name="grass_texture" type="2d" builtin="checker" width="256" height="256" rgb1="0.33 0.45 0.3" rgb2="0.36 0.49 0.33"/>
    <material name="grass_material" texture="grass_texture" texrepeat="10 10" reflectance="0"/>
    <material name="edge_material" rgba="0.92 0.92 0.88 1"/>
    <material name="stag_material" rgba="0.55 0.35 0.17 1"/>
    <material name="antler_material" rgba="0.85 0.78 0.6 1"/>
    <material name="berries_material" rgba="0.7 0.05 0.35 1"/>
    <material name="bush_material" rgba="0.12 0.35 0.12 1"/>
    <material name="stag_zone_material" rgba="0.55 0.35 0.17 0.35"/>
    <material name="berries_zone_material" rgba="0.7 0.05 0.35 0.35"/>
  </asset>
  <worldbody>
    <light name="sun" pos="25 25 60" dir="0.3 0.3 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="ground" type="plane" pos="25 25 0" size="27 27 0.1" material="grass_material" contype="0" conaffinity="0"/>
    <geom name="edge_south" type="box" pos="25 0 0.01" size="25.1 0.1 0.01" material="edge_material" contype="0" conaffinity="0"/>
    <geom name="edge_north" type="box" pos="25 50 0.01" size="25.1 0.1 0.01" material="edge_material" contype="0" conaffinity="0"/>
    <geom name="edge_west" type="box" pos="0 25 0.01" size="0.1 25.1 0.01" material="edge_material" contype="0" conaffinity="0"/>
    <geom name="edge_east" type="box" pos="50 25 0.01" size="0.1 25.1 0.01" material="edge_material" contype="0" conaffinity="0"/>

    <site name="stag" pos="50 10 0" size="0.1" rgba="0.55 0.35 0.17 1"/>
    <geom name="stag_zone" type="cylinder" pos="50 10 0.02" size="1 0.01" material="stag_zone_material" contype="0" conaffinity="0"/>
    <geom name="stag_body" type="capsule" pos="50 10 1.0" size="0.35 0.6" euler="0 90 0" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_head" type="sphere" pos="50.8 10 1.6" size="0.28" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_antlers" type="box" pos="50.8 10 2.1" size="0.05 0.45 0.25" material="antler_material" contype="0" conaffinity="0"/>

    <site name="berries" pos="25 50 0" size="0.1" rgba="0.7 0.05 0.35 1"/>
    <geom name="berries_zone" type="cylinder" pos="25 50 0.02" size="1 0.01" material="berries_zone_material" contype="0" conaffinity="0"/>
    <geom name="berries_bush" type="ellipsoid" pos="25 50 0.6" size="0.9 0.9 0.6" material="bush_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit" type="sphere" pos="25 50 1.25" size="0.3" material="berries_material" contype="0" conaffinity="0"/>

    <site name="spawn_nora" pos="20 5 0" size="0.05"/>
    <site name="spawn_jean" pos="25 5 0" size="0.05"/>
    <site name="spawn_ivan" pos="30 5 0" size="0.05"/>
    <camera name="top" pos="25 25 62" xyaxes="1 0 0 0 1 0" fovy="48"/>
    <camera name="angled" pos="25 -25 30" xyaxes="1 0 0 0 0.538 0.842" fovy="50"/>
  </worldbody>
</mujoco>
