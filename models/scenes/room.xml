<!-- Leaving a Room (SPEC 2.3): a 10 x 10 m room, interior x and y in [0, 10], with a door in
     the middle of the north wall (y = 10) and the exit region north of it.
     Collision (DESIGN): the floor is 0/0 (nothing touches it: robots ride on planar slides), the
     walls are boxes with contype 0 / conaffinity 1 (robots hit them, walls never test each other),
     robots are 1/1 (altruism_mj.games.room sets that, and frictionless condim 1, at build time).
     The door: `wall_north_west` and `wall_north_east` are the two segments left and right of the
     gap; the game resizes them from `RoomConfig.door_width` when it builds the model (MjSpec
     edit), so the width written here (1.0 m, the default) is only what a bare compile shows.
     Robots are attached at spawn_r0 ... spawn_r4 by altruism_mj.scene; the game places them on
     reset. Sites `door` (the door's centre on the wall's inner face) and `exit_line` mark the
     rules' geometry. -->
<mujoco model="room">
  <option timestep="0.02" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="512K"/>
  <statistic center="5 5.5 0" extent="14"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <default class="wall">
      <geom type="box" contype="0" conaffinity="1" condim="1" material="wall_material"/>
    </default>
    <default class="decor">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>
  <asset>
    <texture name="sky_texture" type="skybox" builtin="gradient" rgb1="0.62 0.78 0.95" rgb2="0.25 0.35 0.55" width="512" height="512"/>
    <texture name="floor_texture" type="2d" builtin="checker" width="256" height="256" rgb1="0.72 0.7 0.66" rgb2="0.78 0.76 0.72"/>
    <material name="floor_material" texture="floor_texture" texrepeat="8 8" reflectance="0"/>
    <material name="wall_material" rgba="0.45 0.47 0.52 1"/>
    <material name="exit_material" rgba="0.2 0.7 0.3 0.45"/>
    <material name="door_material" rgba="0.2 0.75 0.3 1" emission="0.5"/>
  </asset>
  <worldbody>
    <light name="sun" pos="5 5 20" dir="0.2 0.3 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" class="decor" type="plane" pos="5 6 0" size="9 9 0.1" material="floor_material"/>

    <!-- walls: 0.2 m thick, 0.5 m high, inner faces on x = 0, x = 10, y = 0 and y = 10 -->
    <geom name="wall_south" class="wall" pos="5 -0.1 0.25" size="5.2 0.1 0.25"/>
    <geom name="wall_west" class="wall" pos="-0.1 5 0.25" size="0.1 5.2 0.25"/>
    <geom name="wall_east" class="wall" pos="10.1 5 0.25" size="0.1 5.2 0.25"/>
    <geom name="wall_north_west" class="wall" pos="2.15 10.1 0.25" size="2.35 0.1 0.25"/>
    <geom name="wall_north_east" class="wall" pos="7.85 10.1 0.25" size="2.35 0.1 0.25"/>

    <!-- the exit region north of the door (visual only) and the rule sites -->
    <geom name="exit_region" class="decor" type="box" pos="5 11.6 0.005" size="4.8 1.4 0.005" material="exit_material"/>
    <geom name="door_sill" class="decor" type="box" pos="5 10.1 0.006" size="0.5 0.1 0.006" material="door_material"/>
    <site name="door" pos="5 10 0" size="0.05" rgba="0.2 0.7 0.3 1"/>
    <site name="exit_line" pos="5 10.35 0" size="0.05" rgba="0.2 0.7 0.3 1"/>

    <site name="spawn_r0" pos="1 2 0" size="0.05"/>
    <site name="spawn_r1" pos="3 2 0" size="0.05"/>
    <site name="spawn_r2" pos="5 2 0" size="0.05"/>
    <site name="spawn_r3" pos="7 2 0" size="0.05"/>
    <site name="spawn_r4" pos="9 2 0" size="0.05"/>
    <camera name="top" pos="5 5.8 17.5" xyaxes="1 0 0 0 1 0" fovy="48"/>
    <camera name="angled" pos="5 -5.5 9.5" xyaxes="1 0 0 0 0.64 0.77" fovy="55"/>
  </worldbody>
</mujoco>
