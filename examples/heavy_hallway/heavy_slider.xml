<!-- Example robot: a 2 kg slider with twice the damping, offering the hallway's interface
     (altruism_mj.robots.SLIDER_INTERFACE): root body "base", slide joint "slide_x" and a
     motor "force_x". Any MJCF file with these names can drive the hallway. -->
<mujoco model="heavy_slider">
  <worldbody>
    <body name="base">
      <joint name="slide_x" type="slide" axis="1 0 0" damping="0.2" limited="true" range="-0.5 1000"/>
      <geom name="hull" type="box" size="0.2 0.15 0.12" pos="0 0 0.12" mass="2" contype="0" conaffinity="0" rgba="0.8 0.8 0.8 1"/>
      <geom name="mast" type="cylinder" size="0.02 0.2" pos="0 0 0.44" mass="0.001" contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
      <site name="center" pos="0 0 0.12" size="0.02"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="force_x" joint="slide_x" gear="1" ctrllimited="true" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
