<mujoco model="psr2_2_trailers">
  <compiler angle="radian"/>
  <option timestep="0.002" impratio="10" integrator="implicitfast" cone="elliptic">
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
      <geom name="chassis" class="chassis" type="box" size="0.4 0.225 0.175" mass="60" pos="0.2 0 0.175" rgba="0.85 0.3 0.25 1"/>
      <geom name="wheel_left_fender" class="chassis" type="box" group="3" size="0.1 0.02 0.1" mass="0" pos="0 0.25 -0.02" rgba="0 0 0 0"/>
      <body name="wheel_left" pos="0 0.25 -0.02">
        <joint name="wheel_left" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0"/>
        <geom name="wheel_left_tyre" class="wheel" type="sphere" size="0.1" mass="1.5"/>
        <geom name="wheel_left_visual" class="visual" type="cylinder" size="0.1 0.02" mass="0" zaxis="0 1 0"/>
      </body>
      <geom name="wheel_right_fender" class="chassis" type="box" group="3" size="0.1 0.02 0.1" mass="0" pos="0 -0.25 -0.02" rgba="0 0 0 0"/>
      <body name="wheel_right" pos="0 -0.25 -0.02">
        <joint name="wheel_right" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0"/>
        <geom name="wheel_right_tyre" class="wheel" type="sphere" size="0.1" mass="1.5"/>
        <geom name="wheel_right_visual" class="visual" type="cylinder" size="0.1 0.02" mass="0" zaxis="0 1 0"/>
      </body>
      <body name="knuckle_left" pos="0.45 0.25 0">
        <inertial pos="0 0 -0.02" mass="0.2" diaginertia="0.001 0.001 0.001"/>
        <joint name="steer_left" class="psr2_2_trailers" type="hinge" axis="0 0 1" range="-0.66512852 0.66512852" armature="0.01" damping="1"/>
        <geom name="front_left_fender" class="chassis" type="box" group="3" size="0.1 0.02 0.1" mass="0" pos="0 0 -0.02" rgba="0 0 0 0"/>
        <body name="front_left" pos="0 0 -0.02">
          <joint name="front_left" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0.02"/>
          <geom name="front_left_tyre" class="wheel" type="sphere" size="0.1" mass="1.5"/>
          <geom name="front_left_visual" class="visual" type="cylinder" size="0.1 0.02" mass="0" zaxis="0 1 0"/>
        </body>
      </body>
      <body name="knuckle_right" pos="0.45 -0.25 0">
        <inertial pos="0 0 -0.02" mass="0.2" diaginertia="0.001 0.001 0.001"/>
        <joint name="steer_right" class="psr2_2_trailers" type="hinge" axis="0 0 1" range="-0.66512852 0.66512852" armature="0.01" damping="1"/>
        <geom name="front_right_fender" class="chassis" type="box" group="3" size="0.1 0.02 0.1" mass="0" pos="0 0 -0.02" rgba="0 0 0 0"/>
        <body name="front_right" pos="0 0 -0.02">
          <joint name="front_right" class="psr2_2_trailers" type="hinge" axis="0 1 0" damping="0.02"/>
          <geom name="front_right_tyre" class="wheel" type="sphere" size="0.1" mass="1.5"/>
          <geom name="front_right_visual" class="visual" type="cylinder" size="0.1 0.02" mass="0" zaxis="0 1 0"/>
        </body>
      </body>
      <site name="axle" class="psr2_2_trailers" pos="0 0 0" size="0.02"/>
      <site name="wheel_left_centre" class="psr2_2_trailers" pos="0 0.25 -0.02" size="0.01"/>
      <site name="wheel_right_centre" class="psr2_2_trailers" pos="0 -0.25 -0.02" size="0.01"/>
      <site name="rear_hitch" class="psr2_2_trailers" pos="-0.3 0 0" size="0.015"/>
      <body pos="-0.3 0 0" name="trailer_1">
        <body name="trailer_1-chassis">
          <joint name="trailer_1-hitch" class="trailer_1" type="hinge" axis="0 0 1" range="-1.5 1.5" damping="0.05"/>
          <geom name="trailer_1-tongue" class="trailer_1-body" type="capsule" size="0.015" mass="0.5" fromto="0 0 0 -0.52 0 0"/>
          <geom name="trailer_1-chassis" class="trailer_1-chassis" type="box" size="0.25 0.18 0.06" mass="12" pos="-0.52 0 0.06" rgba="0.2 0.45 0.8 1"/>
          <geom name="trailer_1-wheel_left_fender" class="trailer_1-chassis" type="box" group="3" size="0.075 0.015 0.075" mass="0" pos="-0.52 0.2 -0.045" rgba="0 0 0 0"/>
          <body name="trailer_1-wheel_left" pos="-0.52 0.2 -0.045">
            <joint name="trailer_1-wheel_left" class="trailer_1" type="hinge" axis="0 1 0" damping="0.02"/>
            <geom name="trailer_1-wheel_left_tyre" class="trailer_1-wheel" type="sphere" size="0.075" mass="0.5"/>
            <geom name="trailer_1-wheel_left_visual" class="trailer_1-visual" type="cylinder" size="0.075 0.015" mass="0" zaxis="0 1 0"/>
          </body>
          <geom name="trailer_1-wheel_right_fender" class="trailer_1-chassis" type="box" group="3" size="0.075 0.015 0.075" mass="0" pos="-0.52 -0.2 -0.045" rgba="0 0 0 0"/>
          <body name="trailer_1-wheel_right" pos="-0.52 -0.2 -0.045">
            <joint name="trailer_1-wheel_right" class="trailer_1" type="hinge" axis="0 1 0" damping="0.02"/>
            <geom name="trailer_1-wheel_right_tyre" class="trailer_1-wheel" type="sphere" size="0.075" mass="0.5"/>
            <geom name="trailer_1-wheel_right_visual" class="trailer_1-visual" type="cylinder" size="0.075 0.015" mass="0" zaxis="0 1 0"/>
          </body>
          <geom name="trailer_1-caster_1" class="trailer_1-ball_caster" type="sphere" size="0.03" pos="-0.32 0 -0.09"/>
          <geom name="trailer_1-caster_2" class="trailer_1-ball_caster" type="sphere" size="0.03" pos="-0.72 0 -0.09"/>
          <site name="trailer_1-axle" class="trailer_1" pos="-0.52 0 0" size="0.02"/>
          <site name="trailer_1-rear_hitch" class="trailer_1" pos="-1.04 0 0" size="0.015"/>
          <body pos="-1.04 0 0" name="trailer_1-trailer_2">
            <body name="trailer_1-trailer_2-chassis">
              <joint name="trailer_1-trailer_2-hitch" class="trailer_1-trailer_2" type="hinge" axis="0 0 1" range="-1.5 1.5" damping="0.05"/>
              <geom name="trailer_1-trailer_2-tongue" class="trailer_1-trailer_2-body" type="capsule" size="0.015" mass="0.5" fromto="0 0 0 -0.52 0 0"/>
              <geom name="trailer_1-trailer_2-chassis" class="trailer_1-trailer_2-chassis" type="box" size="0.25 0.18 0.06" mass="12" pos="-0.52 0 0.06" rgba="0.2 0.45 0.8 1"/>
              <geom name="trailer_1-trailer_2-wheel_left_fender" class="trailer_1-trailer_2-chassis" type="box" group="3" size="0.075 0.015 0.075" mass="0" pos="-0.52 0.2 -0.045" rgba="0 0 0 0"/>
              <body name="trailer_1-trailer_2-wheel_left" pos="-0.52 0.2 -0.045">
                <joint name="trailer_1-trailer_2-wheel_left" class="trailer_1-trailer_2" type="hinge" axis="0 1 0" damping="0.02"/>
                <geom name="trailer_1-trailer_2-wheel_left_tyre" class="trailer_1-trailer_2-wheel" type="sphere" size="0.075" mass="0.5"/>
                <geom name="trailer_1-trailer_2-wheel_left_visual" class="trailer_1-trailer_2-visual" type="cylinder" size="0.075 0.015" mass="0" zaxis="0 1 0"/>
              </body>
              <geom name="trailer_1-trailer_2-wheel_right_fender" class="trailer_1-trailer_2-chassis" type="box" group="3" size="0.075 0.015 0.075" mass="0" pos="-0.52 -0.2 -0.045" rgba="0 0 0 0"/>
              <body name="trailer_1-trailer_2-wheel_right" pos="-0.52 -0.2 -0.045">
                <joint name="trailer_1-trailer_2-wheel_right" class="trailer_1-trailer_2" type="hinge" axis="0 1 0" damping="0.02"/>
                <geom name="trailer_1-trailer_2-wheel_right_tyre" class="trailer_1-trailer_2-wheel" type="sphere" size="0.075" mass="0.5"/>
                <geom name="trailer_1-trailer_2-wheel_right_visual" class="trailer_1-trailer_2-visual" type="cylinder" size="0.075 0.015" mass="0" zaxis="0 1 0"/>
              </body>
              <geom name="trailer_1-trailer_2-caster_1" class="trailer_1-trailer_2-ball_caster" type="sphere" size="0.03" pos="-0.32 0 -0.09"/>
              <geom name="trailer_1-trailer_2-caster_2" class="trailer_1-trailer_2-ball_caster" type="sphere" size="0.03" pos="-0.72 0 -0.09"/>
              <site name="trailer_1-trailer_2-axle" class="trailer_1-trailer_2" pos="-0.52 0 0" size="0.02"/>
              <site name="trailer_1-trailer_2-rear_hitch" class="trailer_1-trailer_2" pos="-1.04 0 0" size="0.015"/>
            </body>
          </body>
        </body>
      </body>
      <camera name="track" class="psr2_2_trailers" fovy="45" pos="-3.142 -4.642 3.428" xyaxes="0.9218147 -0.38763083 0 0.21813014 0.51872957 0.82664314" mode="trackcom"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_left_motor" class="psr2_2_trailers" forcerange="-25 25" joint="wheel_left" kv="60" ctrlrange="-1.25 1.25"/>
    <velocity name="wheel_right_motor" class="psr2_2_trailers" forcerange="-25 25" joint="wheel_right" kv="60" ctrlrange="-1.25 1.25"/>
    <position name="steer_left_servo" class="psr2_2_trailers" ctrlrange="-0.66512852 0.66512852" joint="steer_left" kp="40" timeconst="0.05"/>
    <position name="steer_right_servo" class="psr2_2_trailers" ctrlrange="-0.66512852 0.66512852" joint="steer_right" kp="40" timeconst="0.05"/>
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
