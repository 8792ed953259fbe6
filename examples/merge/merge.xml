<!-- Merge (examples/merge): two lanes that merge into one at x = 8; the finish line is at x = 14.
     ada drives the left lane (y = +0.3), bo the right one (y = -0.3). The sliders move along x
     only: the merge is a rule of the game (examples/merge/core.py), drawn here as the divider
     that ends at the merge line and the single lane beyond it. Nothing in the scene collides;
     robots are attached at the spawn sites by altruism_mj.scene.build_scene. -->
<mujoco model="merge">
  <option timestep="0.05" integrator="Euler"/>
  <size memory="256K"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0"/>
  </visual>
  <asset>
    <texture name="grid_texture" type="2d" builtin="checker" width="256" height="256" rgb1="0.22 0.24 0.27" rgb2="0.28 0.30 0.33"/>
    <material name="floor_material" texture="grid_texture" texrepeat="16 3" reflectance="0"/>
    <material name="lane_material" rgba="0.33 0.35 0.38 1"/>
    <material name="merged_lane_material" rgba="0.38 0.36 0.30 1"/>
    <material name="wall_material" rgba="0.55 0.57 0.6 1"/>
    <material name="divider_material" rgba="0.95 0.95 0.95 1"/>
    <material name="merge_material" rgba="0.95 0.75 0.1 1" emission="0.3"/>
    <material name="finish_material" rgba="0.9 0.1 0.1 1" emission="0.4"/>
  </asset>
  <worldbody>
    <light name="key_light" pos="7 0 12" dir="0 0 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" pos="7 0 0" size="9 2 0.1" material="floor_material" contype="0" conaffinity="0"/>
    <!-- two lanes up to the merge line, one lane after it -->
    <geom name="lane_ada" type="box" pos="3.75 0.3 0.002" size="4.25 0.28 0.002" material="lane_material" contype="0" conaffinity="0"/>
    <geom name="lane_bo" type="box" pos="3.75 -0.3 0.002" size="4.25 0.28 0.002" material="lane_material" contype="0" conaffinity="0"/>
    <geom name="merged_lane" type="box" pos="11.5 0 0.002" size="3.5 0.58 0.002" material="merged_lane_material" contype="0" conaffinity="0"/>
    <geom name="divider" type="box" pos="3.75 0 0.1" size="4.25 0.02 0.1" material="divider_material" contype="0" conaffinity="0"/>
    <geom name="wall_ada" type="box" pos="7 0.65 0.2" size="8 0.04 0.2" material="wall_material" contype="0" conaffinity="0"/>
    <geom name="wall_bo" type="box" pos="7 -0.65 0.2" size="8 0.04 0.2" material="wall_material" contype="0" conaffinity="0"/>
    <geom name="merge_line" type="box" pos="8 0 0.005" size="0.05 0.6 0.005" material="merge_material" contype="0" conaffinity="0"/>
    <geom name="finish_line" type="box" pos="14 0 0.006" size="0.06 0.6 0.006" material="finish_material" contype="0" conaffinity="0"/>
    <geom name="finish_post_ada" type="cylinder" pos="14 0.65 0.6" size="0.05 0.6" material="finish_material" contype="0" conaffinity="0"/>
    <geom name="finish_post_bo" type="cylinder" pos="14 -0.65 0.6" size="0.05 0.6" material="finish_material" contype="0" conaffinity="0"/>
    <site name="merge_point" pos="8 0 0.02" size="0.05"/>
    <site name="spawn_ada" pos="0 0.3 0" size="0.05"/>
    <site name="spawn_bo" pos="0 -0.3 0" size="0.05"/>
    <camera name="top" pos="7 0 13" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <camera name="angled" pos="-3 -6 4.5" xyaxes="0.7 -0.71 0 0.3 0.3 0.9" fovy="55"/>
  </worldbody>
</mujoco>
