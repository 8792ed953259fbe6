<!-- A 1 kg point mass on a slide joint along x, driven by a force motor.
     Dynamics: a = F/m - b v with m = 1 kg and b = 0.1 N s/m (joint damping).
     The joint stops at x = -0.5 (the wall behind the start line); forward it is free.
     The game attaches one copy per agent at a spawn site, with the agent's name as prefix. -->
<mujoco model="slider">
  <worldbody>
    <body name="base">
      <joint name="slide_x" type="slide" axis="1 0 0" damping="0.1" limited="true" range="-0.5 1000"/>
      <geom name="hull" type="sphere" size="0.15" pos="0 0 0.15" mass="1" contype="0" conaffinity="0" rgba="0.8 0.8 0.8 1"/>
      <site name="center" pos="0 0 0.15" size="0.02"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="force_x" joint="slide_x" gear="1" ctrllimited="true" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
