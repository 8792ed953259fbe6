<!-- Continuous Hallway (SPEC 2.1): a 15 m hall, start at x = 0, finish line at x = 15.
     Robots are attached at the spawn sites by altruism_mj.scene; nothing here collides. -->
<mujoco model="hallway">
  <option timestep="0.001" integrator="Euler"/>
  <size memory="256K"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0"/>
  </visual>
  <asset>
    <texture name="grid_texture" type="2d" builtin="checker" width="256" height="256" rgb1="0.22 0.24 0.27" rgb2="0.28 0.30 0.33"/>
    <material name="floor_material" texture="grid_texture" texrepeat="17 3" reflectance="0"/>
    <material name="wall_material" rgba="0.55 0.57 0.6 1"/>
    <material name="finish_material" rgba="0.9 0.1 0.1 1" emission="0.4"/>
    <material name="start_material" rgba="0.95 0.95 0.95 1"/>
  </asset>
  <worldbody>
    <light name="key_light" pos="7.5 0 12" dir="0 0 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" pos="7.5 0 0" size="9 1.5 0.1" material="floor_material" contype="0" conaffinity="0"/>
    <geom name="wall_left" type="box" pos="7.5 1.5 0.25" size="9 0.05 0.25" material="wall_material" contype="0" conaffinity="0"/>
    <geom name="wall_right" type="box" pos="7.5 -1.5 0.25" size="9 0.05 0.25" material="wall_material" contype="0" conaffinity="0"/>
    <geom name="start_line" type="box" pos="0 0 0.004" size="0.04 1.45 0.004" material="start_material" contype="0" conaffinity="0"/>
    <geom name="finish_line" type="box" pos="15 0 0.006" size="0.06 1.45 0.006" material="finish_material" contype="0" conaffinity="0"/>
    <geom name="finish_post_left" type="cylinder" pos="15 1.4 0.6" size="0.05 0.6" material="finish_material" contype="0" conaffinity="0"/>
    <geom name="finish_post_right" type="cylinder" pos="15 -1.4 0.6" size="0.05 0.6" material="finish_material" contype="0" conaffinity="0"/>
    <!-- a banner across the posts, so that the finish line reads from a low camera too -->
    <geom name="finish_banner" type="box" pos="15 0 1.15" size="0.04 1.45 0.09" material="finish_material" contype="0" conaffinity="0"/>
    <site name="spawn_sharon" pos="0 0.5 0" size="0.05"/>
    <site name="spawn_diana" pos="0 -0.5 0" size="0.05"/>
    <camera name="top" pos="7.5 0 14" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <camera name="angled" pos="-3 -7 5" xyaxes="0.7 -0.71 0 0.28 0.28 0.92" fovy="55"/>
  </worldbody>
</mujoco>
