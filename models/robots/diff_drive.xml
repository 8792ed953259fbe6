<!-- A differential-drive robot: a chassis on a free joint, two hinge wheels driven by velocity
     motors, and two passive caster balls (front and rear), all touching the floor through real friction contact.
     Driver (altruism_mj.robots.DiffDriveDriver): heading and speed commands become wheel
     speeds, v = speed * max(cos e, 0) and omega = k e for the heading error e, then
     wheel = (v -+ omega * track / 2) / radius.
     Collision bits: wheels and caster are contype 2 / conaffinity 0, so they touch only what a
     scene marks with conaffinity 2 (the floor); the chassis sphere is contype 1 / conaffinity 1
     for robot-robot and robot-wall contacts where a scene wants them.
     Sizes: chassis radius 0.15 m, wheel radius 0.05 m, track 0.24 m; 2 kg in all. -->
<mujoco model="diff_drive">
  <default>
    <default class="wheel">
      <geom type="sphere" size="0.05" contype="2" conaffinity="0" friction="1.2 0.01 0.001" rgba="0.15 0.15 0.15 1" mass="0.2"/>
      <joint type="hinge" axis="0 1 0" damping="0.002"/>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.05">
      <freejoint name="root"/>
      <geom name="hull" type="sphere" size="0.15" pos="0 0 0.1" mass="0.3" contype="1" conaffinity="1" rgba="0.8 0.8 0.8 1"/>
      <geom name="battery" type="box" size="0.08 0.06 0.02" pos="0 0 0.0" mass="1.1" contype="0" conaffinity="0" rgba="0.2 0.2 0.25 1"/>
      <geom name="nose" type="box" size="0.06 0.025 0.025" pos="0.15 0 0.16" mass="0.01" contype="0" conaffinity="0" rgba="0.98 0.92 0.3 1"/>
      <site name="center" pos="0 0 0.1" size="0.02"/>
      <body name="wheel_left" pos="0 0.12 0">
        <joint name="wheel_left_joint" class="wheel"/>
        <geom name="wheel_left_geom" class="wheel"/>
      </body>
      <body name="wheel_right" pos="0 -0.12 0">
        <joint name="wheel_right_joint" class="wheel"/>
        <geom name="wheel_right_geom" class="wheel"/>
      </body>
      <geom name="caster_rear" type="sphere" size="0.04" pos="-0.1 0 -0.008" mass="0.1" contype="2" conaffinity="0" friction="0.02 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
      <geom name="caster_front" type="sphere" size="0.04" pos="0.1 0 -0.008" mass="0.1" contype="2" conaffinity="0" friction="0.02 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_left_motor" joint="wheel_left_joint" kv="0.5" ctrllimited="true" ctrlrange="-120 120" forcelimited="true" forcerange="-0.4 0.4"/>
    <velocity name="wheel_right_motor" joint="wheel_right_joint" kv="0.5" ctrllimited="true" ctrlrange="-120 120" forcelimited="true" forcerange="-0.4 0.4"/>
  </actuator>
</mujoco>
