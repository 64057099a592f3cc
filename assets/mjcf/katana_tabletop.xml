<!--
  lfd Katana tabletop cell: a Neuronics Katana 6M180 (5 arm DOF + a two-finger gripper) on a pedestal at
  the back of a plain table, five toy blocks, an image-capture cross, a tower spot, an overhead camera
  (blob localisation), a wrist camera (recognition) and a 3/4 front camera (snapshots).

  Frames and units: metres, radians. World z is up; the table top is the plane z = 0. The robot base
  frame (body katana_base, the ROS base_link: the bottom plane of the base housing) sits at world
  (-0.25, 0, 0.12) on a 0.12 m pedestal, axes parallel to the world's.

  Kinematics (every joint about its local z; offsets/rpy of the public katana_description, see
  shared ROBOTS.md): J1 (0 0 0.2015); J2 rpy (pi/2 0 0); J3 (0.19 0 0); J4 (0.139 0 0) rpy (pi 0 0);
  J5 (0.1523 0 0) rpy (pi/2 0 -pi/2); gripper link (0 0 -0.0323) rpy (0 pi/2 0) from J5; tool frame
  (0 0 -0.1505) rpy (0 pi/2 0) from J5, i.e. (0.1182 0 0) in the gripper link. The quaternions below
  are those rpy's: Rx(pi/2) = (0.7071 0.7071 0 0), Rx(pi) = (0 1 0 0),
  Rz(-pi/2)Rx(pi/2) = (0.5 0.5 -0.5 -0.5), Ry(pi/2) = (0.7071 0 0.7071 0).
  Zero pose: tool at (0.6318, 0, 0.2015) in the base frame, tool +x (approach axis) along base +x.

  Gripper: two parallel fingers on slide joints (opening of each finger from the centre line, 0 .. 0.05),
  kept symmetric by an equality; one position actuator katana_gripper on the tendon katana_gripper_gap
  (= sum of both slides = the gap between the pads [m]): ctrl 0.095 open, 0 closed (squeezes with
  kp * gap, at most 10 N). Contact settings follow the measured grasp facts in ROBOTS.md (elliptic
  cones, impratio 10, condim 4, pad solref/solimp, friction 1). Grasps are by contact friction only.

  Collision groups: arm geoms have contype 2 / conaffinity 1, so the arm collides with the table,
  pedestal and blocks (contype 1) but not with itself. Visual-only geoms: contype 0 conaffinity 0.
-->
<mujoco model="katana_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" solver="Newton" cone="elliptic" impratio="10"
          iterations="50" ls_iterations="20"/>
  <statistic center="-0.1 0 0.15" extent="0.9"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="150" elevation="-25"/>
    <quality shadowsize="4096" offsamples="4"/>
    <headlight ambient="0.15 0.15 0.15" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
    <map znear="0.005" zfar="20"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.78 0.84 0.9" rgb2="0.35 0.4 0.48"
             width="256" height="256"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.42 0.4 0.38" rgb2="0.36 0.34 0.32"
             width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="8 8" reflectance="0.05"/>
    <material name="table_mat" rgba="0.66 0.66 0.64 1" specular="0.05" shininess="0.05"/>
    <material name="table_leg_mat" rgba="0.3 0.3 0.32 1"/>
    <material name="pedestal_mat" rgba="0.38 0.4 0.44 1" specular="0.2"/>
    <material name="katana_body" rgba="0.86 0.86 0.84 1" specular="0.4" shininess="0.4"/>
    <material name="katana_joint" rgba="0.18 0.18 0.2 1" specular="0.3"/>
    <material name="katana_accent" rgba="0.1 0.32 0.62 1" specular="0.3"/>
    <material name="katana_pad_mat" rgba="0.08 0.08 0.08 1"/>
    <material name="marker_mat" rgba="0.05 0.05 0.05 1"/>
    <material name="tower_mat" rgba="0.6 0.6 0.58 1"/>
    <material name="red" rgba="0.85 0.12 0.1 1" specular="0.2"/>
    <material name="yellow" rgba="0.95 0.8 0.1 1" specular="0.2"/>
    <material name="green" rgba="0.1 0.65 0.2 1" specular="0.2"/>
    <material name="blue" rgba="0.1 0.3 0.85 1" specular="0.2"/>
    <material name="purple" rgba="0.6 0.15 0.7 1" specular="0.2"/>
    <!-- triangular prism ("roof"): triangle in the x-z plane (base 0.05, height 0.035), extruded
         0.045 along y; vertices about the bounding-box centre. -->
    <mesh name="prism_mesh"
          vertex="-0.025 -0.0225 -0.0175  0.025 -0.0225 -0.0175  0 -0.0225 0.0175
                  -0.025  0.0225 -0.0175  0.025  0.0225 -0.0175  0  0.0225 0.0175"/>
  </asset>

  <default>
    <default class="katana">
      <joint damping="1" armature="0.02"/>
      <geom contype="2" conaffinity="1" material="katana_body"/>
      <position ctrlrange="-3.1 3.1"/>
      <default class="katana_visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="katana_finger">
        <joint type="slide" axis="0 1 0" range="0 0.05" damping="25" armature="0.002"/>
        <geom type="box" material="katana_joint"/>
      </default>
      <default class="katana_pad">
        <geom type="box" material="katana_pad_mat" condim="4" friction="1 0.005 0.0001"
              solref="0.004 1" solimp="0.99 0.999 0.001"/>
      </default>
    </default>
    <default class="block">
      <geom condim="4" friction="1 0.005 0.0001" density="600"/>
    </default>
    <default class="marker">
      <geom contype="0" conaffinity="0" group="2" material="marker_mat"/>
    </default>
  </default>

  <worldbody>
    <light name="light_key" pos="0.6 -0.7 1.6" dir="-0.4 0.45 -0.8" directional="false" castshadow="true"
           diffuse="0.5 0.5 0.48" specular="0.1 0.1 0.1" cutoff="60" exponent="2"/>
    <light name="light_fill" pos="-0.8 0.9 1.4" dir="0.5 -0.5 -0.7" castshadow="false"
           diffuse="0.22 0.22 0.25" specular="0 0 0" cutoff="70"/>
    <light name="light_top" pos="-0.05 0 2.0" dir="0 0 -1" directional="true" castshadow="false"
           diffuse="0.2 0.2 0.2" specular="0 0 0"/>

    <geom name="floor" type="plane" size="3 3 0.05" pos="0 0 -0.75" material="floor_mat"/>

    <!-- Table: top surface is z = 0 (plain uniform colour for background subtraction). -->
    <body name="table" pos="-0.05 0 0">
      <geom name="table_top" type="box" size="0.45 0.42 0.02" pos="0 0 -0.02" material="table_mat"/>
      <geom name="table_leg_1" type="box" size="0.025 0.025 0.355" pos="0.4 0.37 -0.395" material="table_leg_mat"/>
      <geom name="table_leg_2" type="box" size="0.025 0.025 0.355" pos="0.4 -0.37 -0.395" material="table_leg_mat"/>
      <geom name="table_leg_3" type="box" size="0.025 0.025 0.355" pos="-0.4 0.37 -0.395" material="table_leg_mat"/>
      <geom name="table_leg_4" type="box" size="0.025 0.025 0.355" pos="-0.4 -0.37 -0.395" material="table_leg_mat"/>
    </body>

    <!-- Pedestal: 0.12 m so that the top block of a five-block tower (~0.185 m) can be placed top-down. -->
    <body name="pedestal" pos="-0.25 0 0.06">
      <geom name="pedestal_box" type="box" size="0.08 0.08 0.06" material="pedestal_mat"/>
    </body>

    <!-- Image-capture cross (visual only), 0.22 m in front of the robot. -->
    <body name="capture_cross" pos="-0.03 0 0">
      <geom name="capture_cross_x" class="marker" type="box" size="0.05 0.003 0.0004" pos="0 0 0.0004"/>
      <geom name="capture_cross_y" class="marker" type="box" size="0.003 0.05 0.0004" pos="0 0 0.0004"/>
      <site name="capture_cross" pos="0 0 0" size="0.005" rgba="1 1 1 0" group="5"/>
    </body>
    <!-- Tower spot: r 0.175 m from the base at -60 deg (highest top-down reach region). -->
    <site name="tower_spot" pos="-0.1625 -0.15155 0" size="0.03 0.0003" type="cylinder" rgba="0.62 0.62 0.6 1"/>

    <!-- ================================================================ Katana 6M180 -->
    <body name="katana_base" pos="-0.25 0 0.12" childclass="katana">
      <inertial pos="0 0 0.069" mass="1.405" diaginertia="0.0041 0.0037 0.0034"/>
      <geom name="katana_base_box" type="box" size="0.056 0.063 0.069" pos="0 0 0.069"/>
      <geom name="katana_base_plate" class="katana_visual" type="box" size="0.062 0.069 0.004" pos="0 0 0.004"
            material="katana_joint"/>
      <geom name="katana_base_logo" class="katana_visual" type="box" size="0.0015 0.04 0.012" pos="0.0565 0 0.09"
            material="katana_accent"/>
      <body name="katana_link1" pos="0 0 0.2015" gravcomp="1">
        <inertial pos="0 0 -0.03" mass="0.748" diaginertia="0.0008 0.0008 0.0005"/>
        <joint name="katana_j1" axis="0 0 1" range="-3.025528 2.891097" damping="3" armature="0.05"/>
        <geom name="katana_link1_column" type="cylinder" size="0.047 0.03" pos="0 0 -0.032"/>
        <geom name="katana_link1_shoulder" type="cylinder" size="0.04 0.046" quat="0.70710678 0.70710678 0 0"
              material="katana_joint"/>
        <body name="katana_link2" quat="0.70710678 0.70710678 0 0" gravcomp="1">
          <inertial pos="0.095 0 0" mass="0.802" diaginertia="0.0005 0.00265 0.00265"/>
          <joint name="katana_j2" axis="0 0 1" range="-0.135228 2.168572" damping="3" armature="0.05"/>
          <geom name="katana_link2_beam" type="capsule" size="0.03" fromto="0.03 0 0 0.16 0 0"/>
          <geom name="katana_link2_stripe" class="katana_visual" type="box" size="0.06 0.031 0.004"
                pos="0.095 0 0.028" material="katana_accent"/>
          <body name="katana_link3" pos="0.19 0 0" gravcomp="1">
            <inertial pos="0.07 0 0" mass="0.792" diaginertia="0.0005 0.0015 0.0015"/>
            <joint name="katana_j3" axis="0 0 1" range="-2.221804 2.054223" damping="2" armature="0.03"/>
            <geom name="katana_link3_hub" type="cylinder" size="0.036 0.038" material="katana_joint"/>
            <geom name="katana_link3_beam" type="capsule" size="0.028" fromto="0.03 0 0 0.11 0 0"/>
            <body name="katana_link4" pos="0.139 0 0" quat="0 1 0 0" gravcomp="1">
              <inertial pos="0.075 0 0" mass="0.691" diaginertia="0.0004 0.00154 0.00154"/>
              <joint name="katana_j4" axis="0 0 1" range="-2.033309 1.876133" damping="1.2" armature="0.02"/>
              <geom name="katana_link4_hub" type="cylinder" size="0.034 0.036" material="katana_joint"/>
              <geom name="katana_link4_beam" type="capsule" size="0.026" fromto="0.03 0 0 0.13 0 0"/>
              <body name="katana_link5" pos="0.1523 0 0" quat="0.5 0.5 -0.5 -0.5" gravcomp="1">
                <inertial pos="0 0 -0.016" mass="0.256" diaginertia="0.00015 0.00015 0.00012"/>
                <joint name="katana_j5" axis="0 0 1" range="-2.993240 2.870985" damping="0.4" armature="0.01"/>
                <geom name="katana_link5_roll" type="cylinder" size="0.032 0.016" pos="0 0 -0.008"
                      material="katana_joint"/>
                <body name="katana_gripper_link" pos="0 0 -0.0323" quat="0.70710678 0 0.70710678 0" gravcomp="1">
                  <inertial pos="0.017 0 0" mass="0.055" diaginertia="3e-5 3e-5 3e-5"/>
                  <geom name="katana_palm" type="box" size="0.017 0.062 0.03" pos="0.017 0 0"/>
                  <geom name="katana_palm_band" class="katana_visual" type="box" size="0.004 0.063 0.031"
                        pos="0.006 0 0" material="katana_accent"/>
                  <!-- Wrist camera: looks along the approach axis (+x); image up = gripper +y (finger
                       direction), image right = gripper +z. -->
                  <camera name="katana_wrist" pos="0.036 0 0" xyaxes="0 0 1 0 1 0" fovy="55"/>
                  <site name="katana_tool" pos="0.1182 0 0" size="0.004" rgba="1 0.2 0.2 0.6" group="5"/>
                  <body name="katana_finger_left" pos="0.034 0 0" gravcomp="1">
                    <inertial pos="0.048 0.014 0" mass="0.025" diaginertia="8e-6 2.6e-5 2.1e-5"/>
                    <joint name="katana_finger_left_joint" class="katana_finger" axis="0 1 0"/>
                    <geom name="katana_finger_left_geom" class="katana_finger" size="0.048 0.0108 0.028"
                          pos="0.048 0.0148 0"/>
                    <geom name="katana_pad_left" class="katana_pad" size="0.019 0.002 0.024" pos="0.077 0.002 0"/>
                  </body>
                  <body name="katana_finger_right" pos="0.034 0 0" gravcomp="1">
                    <inertial pos="0.048 -0.014 0" mass="0.025" diaginertia="8e-6 2.6e-5 2.1e-5"/>
                    <joint name="katana_finger_right_joint" class="katana_finger" axis="0 -1 0"/>
                    <geom name="katana_finger_right_geom" class="katana_finger" size="0.048 0.0108 0.028"
                          pos="0.048 -0.0148 0"/>
                    <geom name="katana_pad_right" class="katana_pad" size="0.019 0.002 0.024" pos="0.077 -0.002 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- ================================================================ toy blocks (origin = bbox centre) -->
    <body name="block_cube" pos="0.0 0.1 0.0225">
      <freejoint name="block_cube_free"/>
      <geom name="block_cube_geom" class="block" type="box" size="0.0225 0.0225 0.0225" material="red"/>
    </body>
    <body name="block_cylinder" pos="-0.1 0.2 0.0225">
      <freejoint name="block_cylinder_free"/>
      <geom name="block_cylinder_geom" class="block" type="cylinder" size="0.0225 0.0225" material="yellow"/>
    </body>
    <body name="block_prism" pos="0.0 -0.1 0.0175">
      <freejoint name="block_prism_free"/>
      <geom name="block_prism_geom" class="block" type="mesh" mesh="prism_mesh" material="green"/>
    </body>
    <body name="block_brick" pos="-0.2 0.25 0.015">
      <freejoint name="block_brick_free"/>
      <geom name="block_brick_geom" class="block" type="box" size="0.05 0.0225 0.015" material="blue"/>
    </body>
    <body name="block_small_cube" pos="-0.3 -0.25 0.015">
      <freejoint name="block_small_cube_free"/>
      <geom name="block_small_cube_geom" class="block" type="box" size="0.015 0.015 0.015" material="purple"/>
    </body>

    <!-- ================================================================ cameras -->
    <camera name="overhead" pos="-0.05 0 1.8" xyaxes="0 -1 0 1 0 0" fovy="29"/>
    <camera name="front" pos="0.75 -0.9 0.95" xyaxes="0.6877 0.7260 -0.0000 -0.2725 0.2582 0.9269" fovy="45"/>
    <!-- The finished tower, close up from beside it (the pedestal off to the side, not behind it). -->
    <camera name="tower" pos="0.3 -0.12 0.3" xyaxes="-0.0681 0.9977 0 -0.4117 -0.0281 0.9109" fovy="36"/>
  </worldbody>

  <tendon>
    <fixed name="katana_gripper_gap">
      <joint joint="katana_finger_left_joint" coef="1"/>
      <joint joint="katana_finger_right_joint" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint name="katana_finger_mimic" joint1="katana_finger_right_joint" joint2="katana_finger_left_joint"
           polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="katana_a1" class="katana" joint="katana_j1" kp="100" forcerange="-10 10"/>
    <position name="katana_a2" class="katana" joint="katana_j2" kp="100" forcerange="-10 10"/>
    <position name="katana_a3" class="katana" joint="katana_j3" kp="70" forcerange="-6 6"/>
    <position name="katana_a4" class="katana" joint="katana_j4" kp="40" forcerange="-4 4"/>
    <position name="katana_a5" class="katana" joint="katana_j5" kp="15" forcerange="-2 2"/>
    <position name="katana_gripper" class="katana" tendon="katana_gripper_gap" kp="200" forcerange="-10 10"
              ctrlrange="0 0.1"/>
  </actuator>

  <!-- home: arm upright ("candle", out of the overhead view), gripper open (gap 0.095), blocks resting
       in the top-down reach annulus (r 0.22-0.24 m from the base). qpos order: J1-J5, finger slides,
       then each block's free joint (x y z qw qx qy qz). -->
  <keyframe>
    <key name="home"
         qpos="0 2.0 -0.4 0 0  0.0475 0.0475
               -0.0575 0.1348 0.0225 0.953717 0 0 0.300706
               -0.1758 0.2283 0.0225 1 0 0 0
               -0.0325 -0.1014 0.0175 0.976296 0 0 -0.216440
               -0.3195 0.2140 0.0150 0.587785 0 0 0.809017
               -0.2882 -0.2167 0.0150 0.766044 0 0 -0.642788"
         ctrl="0 2.0 -0.4 0 0 0.095"/>
  </keyframe>
</mujoco>
