<!-- A planar point-mass robot: a 2 kg ball on slide x, slide y and a yaw hinge (DESIGN order:
     slides first, so translation is in the world frame, then the hinge that turns the body).
     Driver (altruism_mj.robots.PlanarDriver): velocity servos on the slides track the commanded
     velocity speed * (cos heading, sin heading), force = kv (v_cmd - v), time constant
     m / kv = 0.1 s; a position servo on the yaw hinge turns the body to face the heading.
     Collision: one sphere of radius 0.15 m (contype/conaffinity 1, so a room can make contacts
     real); scenes that need no contacts disable them (the stag field does, with its option flag).
     Grey parts take the agent's colour when a scene attaches the robot; the nose shows heading. -->
<mujoco model="point_mass">
  <worldbody>
    <body name="base">
      <joint name="slide_x" type="slide" axis="1 0 0" damping="0"/>
      <joint name="slide_y" type="slide" axis="0 1 0" damping="0"/>
      <joint name="yaw" type="hinge" axis="0 0 1" armature="0.05" damping="0"/>
      <geom name="hull" type="sphere" size="0.15" pos="0 0 0.15" mass="2" contype="1" conaffinity="1" rgba="0.8 0.8 0.8 1"/>
      <geom name="nose" type="box" size="0.06 0.025 0.025" pos="0.15 0 0.2" mass="0.01" contype="0" conaffinity="0" rgba="0.98 0.92 0.3 1"/>
      <site name="center" pos="0 0 0.15" size="0.02"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="vel_x" joint="slide_x" kv="20" ctrllimited="true" ctrlrange="-10 10"/>
    <velocity name="vel_y" joint="slide_y" kv="20" ctrllimited="true" ctrlrange="-10 10"/>
    <position name="turn" joint="yaw" kp="2" kv="0.6"/>
  </actuator>
</mujoco>
