<!--
  UR-10 (CB series) built from primitive geoms, with a closed Robotiq-2F-85-like gripper.
  Included by ../ur10_push_cell.xml inside <mujoco>; the including file fixes the mount.

  Every link body sits in a standard DH frame of the UR-10 (ROBOTS.md: d1 0.1273, a2 -0.612,
  a3 -0.5723, d4 0.163941, d5 0.1157, d6 0.0922, alpha pi/2 0 0 pi/2 -pi/2 0), each joint turning
  about its body's z axis, so MuJoCo's forward kinematics equals the DH table exactly. Geometry
  offsets along the joint axes (the 0.2209 / -0.1719 / 0.1149 link offsets of the public
  description) only place the tubes; they do not change the kinematics.

  Collision classes: arm geoms contype 2 / conaffinity 1 (no self-collision, collide with the cell
  and the objects, which use contype 1 / conaffinity 3).
-->
<mujoco>
  <default>
    <default class="ur10">
      <joint axis="0 0 1" armature="0.1"/>
      <geom contype="2" conaffinity="1" condim="3" friction="0.8 0.005 0.0001" rgba="0.72 0.72 0.72 1"
            mass="0" group="0"/>
      <position inheritrange="1"/>
      <default class="ur10_size4">
        <joint damping="350"/>
        <position kp="4000" forcerange="-330 330"/>
      </default>
      <default class="ur10_size3">
        <joint damping="200" range="-3.141592653589793 3.141592653589793"/>
        <position kp="3500" forcerange="-150 150"/>
      </default>
      <default class="ur10_size2">
        <joint damping="30"/>
        <position kp="3200" forcerange="-56 56"/>
      </default>
      <default class="ur10_cap">
        <geom rgba="0.28 0.28 0.28 1"/>
      </default>
      <default class="ur10_gripper">
        <geom rgba="0.12 0.12 0.12 1"/>
      </default>
      <default class="ur10_pad">
        <geom rgba="0.22 0.22 0.22 1" friction="0.8 0.005 0.0001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="ur10_base" childclass="ur10" pos="0 0.06 1.43" quat="0 1 0 0">
      <inertial pos="0 0 0.02" mass="4.0" diaginertia="0.0061 0.0061 0.0113"/>
      <geom name="ur10_base_plate" type="cylinder" size="0.09 0.006" pos="0 0 0.006" class="ur10_cap"/>
      <geom name="ur10_base_body" type="cylinder" size="0.075 0.03" pos="0 0 0.036"/>

      <body name="ur10_shoulder_link" gravcomp="1">
        <joint name="ur10_shoulder_pan" class="ur10_size4" range="-6.283185307179586 6.283185307179586"/>
        <inertial pos="0 0 0.12" mass="7.778" diaginertia="0.0314 0.0314 0.0219"/>
        <geom name="ur10_shoulder_col" type="cylinder" size="0.075 0.06" pos="0 0 0.1"/>
        <geom name="ur10_shoulder_cap" type="cylinder" size="0.077 0.01" pos="0 0 0.05" class="ur10_cap"/>

        <!-- frame 1: z = shoulder-lift axis -->
        <body name="ur10_upper_arm_link" pos="0 0 0.1273" quat="0.7071067811865476 0.7071067811865476 0 0"
              gravcomp="1">
          <joint name="ur10_shoulder_lift" class="ur10_size4" range="-6.283185307179586 6.283185307179586"/>
          <inertial pos="-0.306 0 0.176" mass="12.93" diaginertia="0.0255 0.4217 0.4217"/>
          <geom name="ur10_shoulder_joint" type="cylinder" size="0.075 0.075" pos="0 0 0.145"/>
          <geom name="ur10_shoulder_joint_cap" type="cylinder" size="0.077 0.008" pos="0 0 0.228"
                class="ur10_cap"/>
          <geom name="ur10_upper_arm_tube" type="cylinder" size="0.054 0.25" pos="-0.306 0 0.176"
                quat="0.7071067811865476 0 0.7071067811865476 0"/>
          <geom name="ur10_elbow_housing" type="cylinder" size="0.06 0.095" pos="-0.612 0 0.125"/>
          <geom name="ur10_elbow_cap" type="cylinder" size="0.062 0.008" pos="-0.612 0 0.222" class="ur10_cap"/>

          <!-- frame 2: z = elbow axis -->
          <body name="ur10_forearm_link" pos="-0.612 0 0" gravcomp="1">
            <joint name="ur10_elbow" class="ur10_size3"/>
            <inertial pos="-0.286 0 0.049" mass="3.87" diaginertia="0.0035 0.1068 0.1068"/>
            <geom name="ur10_forearm_tube" type="cylinder" size="0.043 0.22" pos="-0.3 0 0.049"
                  quat="0.7071067811865476 0 0.7071067811865476 0"/>
            <geom name="ur10_forearm_root" type="cylinder" size="0.05 0.03" pos="-0.04 0 0.049"
                  quat="0.7071067811865476 0 0.7071067811865476 0"/>

            <!-- frame 3: z = wrist-1 axis -->
            <body name="ur10_wrist_1_link" pos="-0.5723 0 0" gravcomp="1">
              <joint name="ur10_wrist_1" class="ur10_size2" range="-6.283185307179586 6.283185307179586"/>
              <inertial pos="0 0 0.11" mass="1.96" diaginertia="0.0021 0.0021 0.002"/>
              <geom name="ur10_wrist_1_housing" type="cylinder" size="0.045 0.087" pos="0 0 0.122"/>
              <geom name="ur10_wrist_1_cap" type="cylinder" size="0.047 0.006" pos="0 0 0.035" class="ur10_cap"/>

              <!-- frame 4: z = wrist-2 axis -->
              <body name="ur10_wrist_2_link" pos="0 0 0.163941" quat="0.7071067811865476 0.7071067811865476 0 0"
                    gravcomp="1">
                <joint name="ur10_wrist_2" class="ur10_size2" range="-6.283185307179586 6.283185307179586"/>
                <inertial pos="0 0 0.08" mass="1.96" diaginertia="0.0021 0.0021 0.002"/>
                <geom name="ur10_wrist_2_housing" type="cylinder" size="0.045 0.0575" pos="0 0 0.0125"/>

                <!-- frame 5: z = wrist-3 axis -->
                <body name="ur10_wrist_3_link" pos="0 0 0.1157" quat="0.7071067811865476 -0.7071067811865476 0 0"
                      gravcomp="1">
                  <joint name="ur10_wrist_3" class="ur10_size2" range="-6.283185307179586 6.283185307179586"/>
                  <inertial pos="0 0 0.07" mass="0.202" diaginertia="0.0002 0.0002 0.0002"/>
                  <geom name="ur10_wrist_3_housing" type="cylinder" size="0.045 0.06" pos="0 0 0.015"/>
                  <geom name="ur10_flange_disc" type="cylinder" size="0.0315 0.0085" pos="0 0 0.0837" class="ur10_cap"/>
                  <!-- DH frame 6 (tool flange, z out of the flange) -->
                  <site name="ur10_flange" pos="0 0 0.0922" size="0.005" rgba="1 1 1 0" group="4"/>

                  <!-- Closed two-finger gripper (Robotiq 2F-85-like, 0.9 kg). Frame: +x approach
                       (= flange z), fingers side by side along +-y, +z across the fingers. -->
                  <body name="ur10_gripper" pos="0 0 0.0922" quat="0.7071067811865476 0 -0.7071067811865476 0"
                        childclass="ur10_gripper" gravcomp="1">
                    <inertial pos="0.07 0 0" mass="0.9" diaginertia="0.0012 0.0011 0.0011"/>
                    <geom name="ur10_gripper_coupling" type="cylinder" size="0.0375 0.008" pos="0.008 0 0"
                          quat="0.7071067811865476 0 0.7071067811865476 0"/>
                    <geom name="ur10_gripper_housing" type="box" size="0.037 0.044 0.0325" pos="0.053 0 0"/>
                    <geom name="ur10_gripper_front" type="cylinder" size="0.0325 0.043" pos="0.09 0 0"
                          quat="0.7071067811865476 0.7071067811865476 0 0"/>
                    <geom name="ur10_finger_left_link" type="capsule" size="0.0095"
                          fromto="0.1 0.034 0 0.134 0.0115 0"/>
                    <geom name="ur10_finger_right_link" type="capsule" size="0.0095"
                          fromto="0.1 -0.034 0 0.134 -0.0115 0"/>
                    <geom name="ur10_pad_left" class="ur10_pad" type="box" size="0.019 0.0055 0.011"
                          pos="0.153 0.0055 0"/>
                    <geom name="ur10_pad_right" class="ur10_pad" type="box" size="0.019 0.0055 0.011"
                          pos="0.153 -0.0055 0"/>
                    <!-- wrist camera on the upper side at the study's push pose (tool -z is up when
                         roll = pi), looking along the approach axis, tilted 15 deg toward the tips -->
                    <geom name="ur10_wrist_cam_box" type="box" size="0.045 0.025 0.012" pos="0.06 0 -0.047"
                          rgba="0.05 0.05 0.05 1"/>
                    <camera name="ur10_wrist" pos="0.106 0 -0.047" xyaxes="0 1 0 0.2588 0 -0.9659" fovy="70"/>
                    <!-- tool point: 16.5 cm past the flange, +x = approach -->
                    <site name="ur10_tcp" pos="0.165 0 0" size="0.006" rgba="0 1 0 0.6" group="4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- the base is welded to the world, so MuJoCo does not filter its pair with the shoulder -->
    <exclude body1="ur10_base" body2="ur10_shoulder_link"/>
  </contact>

  <actuator>
    <position name="ur10_a1" joint="ur10_shoulder_pan" class="ur10_size4"/>
    <position name="ur10_a2" joint="ur10_shoulder_lift" class="ur10_size4"/>
    <position name="ur10_a3" joint="ur10_elbow" class="ur10_size3"/>
    <position name="ur10_a4" joint="ur10_wrist_1" class="ur10_size2"/>
    <position name="ur10_a5" joint="ur10_wrist_2" class="ur10_size2"/>
    <position name="ur10_a6" joint="ur10_wrist_3" class="ur10_size2"/>
  </actuator>
</mujoco>
