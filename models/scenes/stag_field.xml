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
    <material name="berries_material" rgba="0.7 0.05 0.35 1" emission="0.25"/>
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

    <!-- The goals' markers are large (a 4 m stag, a 4 m bush) so that they read from any camera
         over the 50 m field; all are decoration (contype 0, conaffinity 0, and the scene has no
         contacts). Every geom named stag_* or berries_* moves with its goal. -->
    <site name="stag" pos="50 10 0" size="0.1" rgba="0.55 0.35 0.17 1"/>
    <geom name="stag_zone" type="cylinder" pos="50 10 0.02" size="1 0.01" material="stag_zone_material" contype="0" conaffinity="0"/>
    <geom name="stag_body" type="capsule" pos="50 10 2.1" size="0.75 1.2" euler="0 90 0" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_leg_front_left" type="capsule" fromto="51.0 10.45 1.6 51.0 10.45 0.1" size="0.17" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_leg_front_right" type="capsule" fromto="51.0 9.55 1.6 51.0 9.55 0.1" size="0.17" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_leg_back_left" type="capsule" fromto="49.0 10.45 1.6 49.0 10.45 0.1" size="0.17" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_leg_back_right" type="capsule" fromto="49.0 9.55 1.6 49.0 9.55 0.1" size="0.17" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_neck" type="capsule" fromto="51.3 10 2.4 51.9 10 3.4" size="0.32" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_head" type="ellipsoid" pos="52.1 10 3.6" size="0.6 0.38 0.38" material="stag_material" contype="0" conaffinity="0"/>
    <geom name="stag_antler_left" type="capsule" fromto="51.9 10.2 3.9 51.6 11.1 5.2" size="0.09" material="antler_material" contype="0" conaffinity="0"/>
    <geom name="stag_antler_right" type="capsule" fromto="51.9 9.8 3.9 51.6 8.9 5.2" size="0.09" material="antler_material" contype="0" conaffinity="0"/>
    <geom name="stag_tine_left" type="capsule" fromto="51.75 10.65 4.55 52.3 10.9 5.1" size="0.07" material="antler_material" contype="0" conaffinity="0"/>
    <geom name="stag_tine_right" type="capsule" fromto="51.75 9.35 4.55 52.3 9.1 5.1" size="0.07" material="antler_material" contype="0" conaffinity="0"/>

    <site name="berries" pos="25 50 0" size="0.1" rgba="0.7 0.05 0.35 1"/>
    <geom name="berries_zone" type="cylinder" pos="25 50 0.02" size="1 0.01" material="berries_zone_material" contype="0" conaffinity="0"/>
    <geom name="berries_bush" type="ellipsoid" pos="25 50 1.2" size="2.1 2.1 1.3" material="bush_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit" type="sphere" pos="25 50 2.45" size="0.45" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_east" type="sphere" pos="26.5 50 1.95" size="0.42" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_west" type="sphere" pos="23.5 50 1.95" size="0.42" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_south" type="sphere" pos="25 48.5 1.95" size="0.42" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_north" type="sphere" pos="25 51.5 1.95" size="0.42" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_southeast" type="sphere" pos="26.1 48.9 1.3" size="0.4" material="berries_material" contype="0" conaffinity="0"/>
    <geom name="berries_fruit_southwest" type="sphere" pos="23.9 48.9 1.3" size="0.4" material="berries_material" contype="0" conaffinity="0"/>

    <site name="spawn_nora" pos="20 5 0" size="0.05"/>
    <site name="spawn_jean" pos="25 5 0" size="0.05"/>
    <site name="spawn_ivan" pos="30 5 0" size="0.05"/>
    <camera name="top" pos="25 25 62" xyaxes="1 0 0 0 1 0" fovy="48"/>
    <camera name="angled" pos="25 -25 30" xyaxes="1 0 0 0 0.538 0.842" fovy="50"/>
  </worldbody>
</mujoco>
