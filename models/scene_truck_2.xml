<mujoco model="psr2_2_trailers_scene">
  <include file="truck_2.xml"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.8" rgb2="0.72 0.72 0.7" width="512" height="512"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.95 0.97" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 6" dir="0 0 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" condim="3" priority="1" size="0 0 0.05" material="floor" friction="1 0.005 0.0001" solref="0.002 1"/>
    <camera name="top" fovy="45" pos="0 0 14" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
