<mujoco model="psr2_2_trailers">
  <compiler angle="radian"/>
  <option timestep="0.001" impratio="10" integrator="Euler" cone="elliptic">
    <flag autoreset="disable"/>
  </option>
  <default>
    <default class="psr2_2_trailers">
      <default class="body">
        <geom contype="0" conaffinity="0"/>
      </default>
      <default class="chassis">
        <geom contype="2" conaffinity="2"/>
      </default>
      <default class="wheel">
        <geom condim="3" group="3" priority="0" friction="1 0.005 0.0001" rgba="0.1 0.1 0.1 0.3"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="ball_caster">
        <geom condim="1" priority="2" friction="0 0 0" mass="0.1" rgba="0.6 0.6 0.6 1"/>
      </default>
    </default>
    <default class="trailer_1">
      <default class="trailer_1-body">
        <geom contype="0" conaffinity="0"/>
      </default>
      <default class="trailer_1-chassis">
        <geom contype="2" conaffinity="2"/>
      </default>
      <default class="trailer_1-wheel">
        <geom condim="3" group="3" priority="0" friction="1 0.005 0.0001" rgba="0.1 0.1 0.1 0.3"/>
      </default>
      <default class="trailer_1-visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="trailer_1-ball_caster">
        <geom condim="1" priority="2" friction="0 0 0" mass="0.1" rgba="0.6 0.6 0.6 1"/>
      </default>
    </default>
    <default class="trailer_1-trailer_2">
      <default class="trailer_1-trailer_2-body">
        <geom contype="0" conaffinity="0"/>
      </default>
      <default class="trailer_1-trailer_2-chassis">
        <geom contype="2" conaffinity="2"/>
      </default>
      <default class="trailer_1-trailer_2-wheel">
        <geom condim="3" group="3" priority="0" friction="1 0.005 0.0001" rgba="0.1 0.1 0.1 0.3"/>
      </default>
      <default class="trailer_1-trailer_2-visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="trailer_1-trailer_2-ball_caster">
        <geom condim="1" priority="2" friction="0 0 0" mass="0.1" rgba="0.6 0.6 0.6 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="robot" pos="0 0 0.12">
      <freejoint name="root"/>
      <geom name="chassis" class="chassis" type="box" size="3.5 1.25 0.6" mass="9000" pos="2.5 0 0.6" rgba="0.85 0.3 0.25 1"/>
      <geom name="wheel_left_fender" class="chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="0 1 0.38" rgba="0 0 0 0"/>
      <body name="wheel_left" pos="0 1 0.38">
        <joint name="wheel_left" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0"/>
        <geom name="wheel_left_tyre" class="wheel" type="sphere" size="0.5" mass="100"/>
        <geom name="wheel_left_visual" class="visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
      </body>
      <geom name="wheel_right_fender" class="chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="0 -1 0.38" rgba="0 0 0 0"/>
      <body name="wheel_right" pos="0 -1 0.38">
        <joint name="wheel_right" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0"/>
        <geom name="wheel_right_tyre" class="wheel" type="sphere" size="0.5" mass="100"/>
        <geom name="wheel_right_visual" class="visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
      </body>
      <body name="knuckle_left" pos="4.62 1 0">
        <inertial pos="0 0 0.38" mass="0.2" diaginertia="0.001 0.001 0.001"/>
        <joint name="steer_left" class="psr2_2_trailers" type="hinge" axis="0 0 1" range="-0.83744492 0.83744492" armature="0.01" damping="600"/>
        <geom name="front_left_fender" class="chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="0 0 0.38" rgba="0 0 0 0"/>
        <body name="front_left" pos="0 0 0.38">
          <joint name="front_left" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0.02"/>
          <geom name="front_left_tyre" class="wheel" type="sphere" size="0.5" mass="100"/>
          <geom name="front_left_visual" class="visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
        </body>
      </body>
      <body name="knuckle_right" pos="4.62 -1 0">
        <inertial pos="0 0 0.38" mass="0.2" diaginertia="0.001 0.001 0.001"/>
        <joint name="steer_right" class="psr2_2_trailers" type="hinge" axis="0 0 1" range="-0.83744492 0.83744492" armature="0.01" damping="600"/>
        <geom name="front_right_fender" class="chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="0 0 0.38" rgba="0 0 0 0"/>
        <body name="front_right" pos="0 0 0.38">
          <joint name="front_right" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0.02"/>
          <geom name="front_right_tyre" class="wheel" type="sphere" size="0.5" mass="100"/>
          <geom name="front_right_visual" class="visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
        </body>
      </body>
      <site name="axle" class="psr2_2_trailers" pos="0 0 0" size="0.02"/>
      <site name="wheel_left_centre" class="psr2_2_trailers" pos="0 1 0.38" size="0.01"/>
      <site name="wheel_right_centre" class="psr2_2_trailers" pos="0 -1 0.38" size="0.01"/>
      <site name="rear_hitch" class="psr2_2_trailers" pos="-1.66 0 0" size="0.015"/>
      <body pos="-1.66 0 0" name="trailer_1">
        <body name="trailer_1-chassis">
          <joint name="trailer_1-hitch" class="trailer_1" type="hinge" axis="0 0 1" range="-1.5 1.5" damping="0.05"/>
          <geom name="trailer_1-tongue" class="trailer_1-body" type="capsule" size="0.015" mass="0.5" fromto="0 0 0 -3.87 0 0"/>
          <geom name="trailer_1-chassis" class="trailer_1-chassis" type="box" size="1 1.25 0.4" mass="1500" pos="-3.87 0 0.4" rgba="0.2 0.45 0.8 1"/>
          <geom name="trailer_1-wheel_left_fender" class="trailer_1-chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="-3.87 1 0.38" rgba="0 0 0 0"/>
          <body name="trailer_1-wheel_left" pos="-3.87 1 0.38">
            <joint name="trailer_1-wheel_left" class="trailer_1" type="hinge" axis="0 1 0" damping="0.02"/>
            <geom name="trailer_1-wheel_left_tyre" class="trailer_1-wheel" type="sphere" size="0.5" mass="100"/>
            <geom name="trailer_1-wheel_left_visual" class="trailer_1-visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
          </body>
          <geom name="trailer_1-wheel_right_fender" class="trailer_1-chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="-3.87 -1 0.38" rgba="0 0 0 0"/>
          <body name="trailer_1-wheel_right" pos="-3.87 -1 0.38">
            <joint name="trailer_1-wheel_right" class="trailer_1" type="hinge" axis="0 1 0" damping="0.02"/>
            <geom name="trailer_1-wheel_right_tyre" class="trailer_1-wheel" type="sphere" size="0.5" mass="100"/>
            <geom name="trailer_1-wheel_right_visual" class="trailer_1-visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
          </body>
          <geom name="trailer_1-caster_1" class="trailer_1-ball_caster" type="sphere" size="0.03" pos="-3.07 0 -0.09"/>
          <geom name="trailer_1-caster_2" class="trailer_1-ball_caster" type="sphere" size="0.03" pos="-4.67 0 -0.09"/>
          <site name="trailer_1-axle" class="trailer_1" pos="-3.87 0 0" size="0.02"/>
          <site name="trailer_1-rear_hitch" class="trailer_1" pos="-3.87 0 0" size="0.015"/>
          <body pos="-3.87 0 0" name="trailer_1-trailer_2">
            <body name="trailer_1-trailer_2-chassis">
              <joint name="trailer_1-trailer_2-hitch" class="trailer_1-trailer_2" type="hinge" axis="0 0 1" range="-1.5 1.5" damping="0.05"/>
              <geom name="trailer_1-trailer_2-tongue" class="trailer_1-trailer_2-body" type="capsule" size="0.015" mass="0.5" fromto="0 0 0 -8 0 0"/>
              <geom name="trailer_1-trailer_2-chassis" class="trailer_1-trailer_2-chassis" type="box" size="5.75 1.25 0.6" mass="8000" pos="-4.25 0 0.6" rgba="0.2 0.45 0.8 1"/>
              <geom name="trailer_1-trailer_2-wheel_left_fender" class="trailer_1-trailer_2-chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="-8 1 0.38" rgba="0 0 0 0"/>
              <body name="trailer_1-trailer_2-wheel_left" pos="-8 1 0.38">
                <joint name="trailer_1-trailer_2-wheel_left" class="trailer_1-trailer_2" type="hinge" axis="0 1 0" damping="0.02"/>
                <geom name="trailer_1-trailer_2-wheel_left_tyre" class="trailer_1-trailer_2-wheel" type="sphere" size="0.5" mass="100"/>
                <geom name="trailer_1-trailer_2-wheel_left_visual" class="trailer_1-trailer_2-visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
              </body>
              <geom name="trailer_1-trailer_2-wheel_right_fender" class="trailer_1-trailer_2-chassis" type="box" group="3" size="0.5 0.2 0.5" mass="0" pos="-8 -1 0.38" rgba="0 0 0 0"/>
              <body name="trailer_1-trailer_2-wheel_right" pos="-8 -1 0.38">
                <joint name="trailer_1-trailer_2-wheel_right" class="trailer_1-trailer_2" type="hinge" axis="0 1 0" damping="0.02"/>
                <geom name="trailer_1-trailer_2-wheel_right_tyre" class="trailer_1-trailer_2-wheel" type="sphere" size="0.5" mass="100"/>
                <geom name="trailer_1-trailer_2-wheel_right_visual" class="trailer_1-trailer_2-visual" type="cylinder" size="0.5 0.2" mass="0" zaxis="0 1 0"/>
              </body>
              <geom name="trailer_1-trailer_2-caster_1" class="trailer_1-trailer_2-ball_caster" type="sphere" size="0.03" pos="-6 0 -0.09"/>
              <geom name="trailer_1-trailer_2-caster_2" class="trailer_1-trailer_2-ball_caster" type="sphere" size="0.03" pos="-10 0 -0.09"/>
              <site name="trailer_1-trailer_2-axle" class="trailer_1-trailer_2" pos="-8 0 0" size="0.02"/>
              <site name="trailer_1-trailer_2-rear_hitch" class="trailer_1-trailer_2" pos="-10 0 0" size="0.015"/>
            </body>
          </body>
        </body>
      </body>
      <camera name="track" class="psr2_2_trailers" fovy="45" pos="-14.977 -16.477 11.318" xyaxes="0.91608969 -0.40097341 0 0.21355391 0.48789903 0.84637419" mode="trackcom"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_left_motor" class="psr2_2_trailers" forcerange="-20000 20000" joint="wheel_left" kv="20000" ctrlrange="-4 4"/>
    <velocity name="wheel_right_motor" class="psr2_2_trailers" forcerange="-20000 20000" joint="wheel_right" kv="20000" ctrlrange="-4 4"/>
    <position name="steer_left_servo" class="psr2_2_trailers" ctrlrange="-0.83744492 0.83744492" joint="steer_left" kp="12000" timeconst="0.1"/>
    <position name="steer_right_servo" class="psr2_2_trailers" ctrlrange="-0.83744492 0.83744492" joint="steer_right" kp="12000" timeconst="0.1"/>
  </actuator>
  <sensor>
    <framepos name="robot_pos" objtype="site" objname="axle"/>
    <framequat name="robot_quat" objtype="site" objname="axle"/>
    <jointvel name="wheel_left_vel" joint="wheel_left"/>
    <jointvel name="wheel_right_vel" joint="wheel_right"/>
    <velocimeter name="wheel_left_centre_vel" site="wheel_left_centre"/>
    <velocimeter name="wheel_right_centre_vel" site="wheel_right_centre"/>
    <velocimeter name="axle_vel" site="axle"/>
    <jointpos name="wheel_left_angle" joint="wheel_left"/>
    <jointpos name="wheel_right_angle" joint="wheel_right"/>
    <gyro name="robot_gyro" site="axle"/>
    <actuatorfrc name="wheel_left_motor_torque" actuator="wheel_left_motor"/>
    <actuatorfrc name="wheel_right_motor_torque" actuator="wheel_right_motor"/>
    <contact name="chassis_touch" geom1="chassis" data="found"/>
    <contact name="wheel_left_tyre_ground" geom1="wheel_left_tyre" data="found"/>
    <contact name="wheel_right_tyre_ground" geom1="wheel_right_tyre" data="found"/>
    <contact name="front_left_tyre_ground" geom1="front_left_tyre" data="found"/>
    <contact name="front_right_tyre_ground" geom1="front_right_tyre" data="found"/>
    <jointpos name="steer_left_angle" joint="steer_left"/>
    <jointpos name="steer_right_angle" joint="steer_right"/>
    <jointpos name="trailer_1-hitch_pot" joint="trailer_1-hitch"/>
    <velocimeter name="trailer_1-axle_vel" site="trailer_1-axle"/>
    <contact name="trailer_1-chassis_touch" geom1="trailer_1-chassis" data="found"/>
    <contact name="trailer_1-wheel_left_tyre_ground" geom1="trailer_1-wheel_left_tyre" data="found"/>
    <contact name="trailer_1-wheel_right_tyre_ground" geom1="trailer_1-wheel_right_tyre" data="found"/>
    <framequat name="trailer_1-axle_quat" objtype="site" objname="trailer_1-axle"/>
    <jointpos name="trailer_1-trailer_2-hitch_pot" joint="trailer_1-trailer_2-hitch"/>
    <velocimeter name="trailer_1-trailer_2-axle_vel" site="trailer_1-trailer_2-axle"/>
    <contact name="trailer_1-trailer_2-chassis_touch" geom1="trailer_1-trailer_2-chassis" data="found"/>
    <contact name="trailer_1-trailer_2-wheel_left_tyre_ground" geom1="trailer_1-trailer_2-wheel_left_tyre" data="found"/>
    <contact name="trailer_1-trailer_2-wheel_right_tyre_ground" geom1="trailer_1-trailer_2-wheel_right_tyre" data="found"/>
    <framequat name="trailer_1-trailer_2-axle_quat" objtype="site" objname="trailer_1-trailer_2-axle"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0.12 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
