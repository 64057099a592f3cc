<!--
  The UR-10 push cell of the study (chapter 3): a UR-10 hung upside down 1.43 m above a 2 m x 2 m
  table (6 cm off centre in y), table halves of wood (x < 0) and rubber (x > 0) by default (flip them
  at run time with lfd.sim.ur10_scene.set_table_surface), 5 cm perimeter walls, four 4 cm pillars,
  a ceiling, four corner depth cameras 1.03 m above the table aimed at its centre, a wrist and a
  side camera, and three objects: a red ball, a blue rubber duck, a yellow toy brick.

  World frame: origin at the centre of the table top, z up. Table top at z = 0.
  Collision classes: cell and objects contype 1 / conaffinity 3, arm contype 2 / conaffinity 1.
  Colours: everything but the objects is neutral grey or wood with B/G > 0.75 so that no cell
  surface passes the study's RGB filters (red R>60 G<75 B<20, blue R<75 G<75 B>75,
  yellow R>100 G>100 B<75) under the scene's white lights.
-->
<mujoco model="ur10_push_cell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <size memory="20M"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="135" elevation="-25"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
    <!-- software GL here: 1024 shadow map and no MSAA keep a 640x480 render near 50 ms (no mixed
         colours at object edges either, like a Kinect) -->
    <quality shadowsize="1024" offsamples="0"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.75 0.75" rgb2="0.35 0.35 0.35"
             width="256" height="256"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.42 0.42 0.42" rgb2="0.36 0.36 0.36"
             width="512" height="512"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="8 8" specular="0" shininess="0"/>
    <material name="matte" specular="0" shininess="0" reflectance="0"/>
  </asset>

  <default>
    <default class="cell">
      <geom contype="1" conaffinity="3" condim="3" friction="0.6 0.005 0.0001" rgba="0.7 0.7 0.7 1"
            material="matte"/>
      <default class="cell_visual">
        <geom contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
      </default>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="3" material="matte"/>
    </default>
    <default class="duck">
      <geom contype="1" conaffinity="3" material="matte" rgba="0.1 0.2 0.85 1" condim="4"
            friction="0.35 0.005 0.0" solref="0.02 0.8" solimp="0.85 0.95 0.003"/>
    </default>
    <default class="brick">
      <geom contype="1" conaffinity="3" material="matte" rgba="1.0 0.93 0.05 1" condim="3"
            friction="0.35 0.005 0.0" mass="0.001"/>
    </default>
  </default>

  <include file="ur10/arm.xml"/>

  <worldbody>
    <light name="top" pos="0 0 1.38" dir="0 0 -1" directional="true" castshadow="true"
           diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05" ambient="0 0 0"/>
    <light name="fill" pos="1.5 -1.5 1.3" dir="-1 1 -0.8" directional="true" castshadow="false"
           diffuse="0.12 0.12 0.12" specular="0 0 0"/>
    <geom name="floor" type="plane" size="5 5 0.1" pos="0 0 -0.8" material="floor_mat" contype="1"
          conaffinity="3"/>

    <!-- table: two halves, default wood (x < 0) and rubber (x > 0) -->
    <body name="table" childclass="cell">
      <geom name="table_half_a" type="box" size="0.5 1 0.02" pos="-0.5 0 -0.02"
            rgba="0.72 0.58 0.45 1" friction="0.4 0.005 0.001"/>
      <geom name="table_half_b" type="box" size="0.5 1 0.02" pos="0.5 0 -0.02"
            rgba="0.17 0.17 0.17 1" friction="1.0 0.01 0.004"/>
      <geom name="table_leg_1" class="cell_visual" type="box" size="0.03 0.03 0.38" pos="0.93 0.93 -0.42"/>
      <geom name="table_leg_2" class="cell_visual" type="box" size="0.03 0.03 0.38" pos="-0.93 0.93 -0.42"/>
      <geom name="table_leg_3" class="cell_visual" type="box" size="0.03 0.03 0.38" pos="-0.93 -0.93 -0.42"/>
      <geom name="table_leg_4" class="cell_visual" type="box" size="0.03 0.03 0.38" pos="0.93 -0.93 -0.42"/>
      <geom name="table_apron" class="cell_visual" type="box" size="0.98 0.98 0.03" pos="0 0 -0.07"
            rgba="0.45 0.45 0.45 1"/>
    </body>

    <!-- 5 cm perimeter walls (2 cm thick, on the table's edge) -->
    <body name="walls" childclass="cell">
      <geom name="wall_px" type="box" size="0.01 1 0.025" pos="0.99 0 0.025" rgba="0.82 0.82 0.82 1"/>
      <geom name="wall_nx" type="box" size="0.01 1 0.025" pos="-0.99 0 0.025" rgba="0.82 0.82 0.82 1"/>
      <geom name="wall_py" type="box" size="0.98 0.01 0.025" pos="0 0.99 0.025" rgba="0.82 0.82 0.82 1"/>
      <geom name="wall_ny" type="box" size="0.98 0.01 0.025" pos="0 -0.99 0.025" rgba="0.82 0.82 0.82 1"/>
    </body>

    <!-- frame: four 4 cm x 4 cm pillars 1.43 m long and the ceiling 1.43 m above the table -->
    <body name="cell_frame" childclass="cell">
      <geom name="pillar_1" type="box" size="0.02 0.02 0.715" pos="0.96 0.96 0.715" rgba="0.6 0.6 0.6 1"/>
      <geom name="pillar_2" type="box" size="0.02 0.02 0.715" pos="-0.96 0.96 0.715" rgba="0.6 0.6 0.6 1"/>
      <geom name="pillar_3" type="box" size="0.02 0.02 0.715" pos="-0.96 -0.96 0.715" rgba="0.6 0.6 0.6 1"/>
      <geom name="pillar_4" type="box" size="0.02 0.02 0.715" pos="0.96 -0.96 0.715" rgba="0.6 0.6 0.6 1"/>
      <geom name="ceiling" type="box" size="1 1 0.01" pos="0 0 1.44" rgba="0.55 0.55 0.55 1"/>
      <!-- Kinect housings on the pillars (visual only), just behind each depth camera -->
      <geom name="kinect_1" class="cell_visual" type="box" size="0.03 0.14 0.025" pos="0.975 0.975 1.05"
            euler="0 0 -0.7853981633974483" rgba="0.1 0.1 0.1 1"/>
      <geom name="kinect_2" class="cell_visual" type="box" size="0.03 0.14 0.025" pos="-0.975 0.975 1.05"
            euler="0 0 0.7853981633974483" rgba="0.1 0.1 0.1 1"/>
      <geom name="kinect_3" class="cell_visual" type="box" size="0.03 0.14 0.025" pos="-0.975 -0.975 1.05"
            euler="0 0 -0.7853981633974483" rgba="0.1 0.1 0.1 1"/>
      <geom name="kinect_4" class="cell_visual" type="box" size="0.03 0.14 0.025" pos="0.975 -0.975 1.05"
            euler="0 0 0.7853981633974483" rgba="0.1 0.1 0.1 1"/>
    </body>

    <!-- Kinect-like depth cameras (fovy 45 deg, 4:3), 1.03 m above the table, aimed at its centre -->
    <camera name="depth_cam_1" pos="0.94 0.94 1.03" fovy="45"
            xyaxes="-0.7071 0.7071 0 -0.4331 -0.4331 0.7905"/>
    <camera name="depth_cam_2" pos="-0.94 0.94 1.03" fovy="45"
            xyaxes="-0.7071 -0.7071 0 0.4331 -0.4331 0.7905"/>
    <camera name="depth_cam_3" pos="-0.94 -0.94 1.03" fovy="45"
            xyaxes="0.7071 -0.7071 0 0.4331 0.4331 0.7905"/>
    <camera name="depth_cam_4" pos="0.94 -0.94 1.03" fovy="45"
            xyaxes="0.7071 0.7071 0 -0.4331 0.4331 0.7905"/>
    <!-- side camera on a tripod outside the frame: overview for snapshots and videos -->
    <camera name="side" pos="0.6 -2.35 1.3" fovy="52" xyaxes="0.9689 0.2474 0 -0.0943 0.3693 0.9245"/>

    <!-- red ball: 7 cm, condim 6 with rolling friction from the surface so it stops -->
    <body name="ball" pos="0.3 -0.3 0.035">
      <freejoint name="ball_joint"/>
      <geom name="ball_geom" class="object" type="sphere" size="0.035" mass="0.06" rgba="0.85 0.06 0.0 1"
            condim="6" friction="0.3 0.001 0.0"/>
    </body>

    <!-- blue rubber duck: flat base disc, ellipsoid body, head, beak and tail; soft-ish contact -->
    <body name="duck" pos="-0.3 -0.3 0" childclass="duck">
      <freejoint name="duck_joint"/>
      <geom name="duck_base" type="cylinder" size="0.04 0.006" pos="0 0 0.006" mass="0.03"/>
      <geom name="duck_body" type="ellipsoid" size="0.052 0.04 0.03" pos="0 0 0.034" mass="0.02"/>
      <geom name="duck_head" type="sphere" size="0.024" pos="0.028 0 0.078" mass="0.008"/>
      <geom name="duck_beak" type="ellipsoid" size="0.016 0.013 0.006" pos="0.055 0 0.074" mass="0.001"
            rgba="0.05 0.1 0.6 1"/>
      <geom name="duck_tail" type="ellipsoid" size="0.016 0.02 0.012" pos="-0.045 0 0.052" mass="0.002"
            euler="0 -0.6 0"/>
    </body>

    <!-- yellow toy brick: an 8 x 4 x 4.8 cm block with eight studs -->
    <body name="brick" pos="0.3 0.35 0" childclass="brick">
      <freejoint name="brick_joint"/>
      <geom name="brick_geom" type="box" size="0.04 0.02 0.024" pos="0 0 0.024" mass="0.06"/>
      <geom name="brick_stud_1" type="cylinder" size="0.006 0.004" pos="0.03 0.01 0.052"/>
      <geom name="brick_stud_2" type="cylinder" size="0.006 0.004" pos="0.01 0.01 0.052"/>
      <geom name="brick_stud_3" type="cylinder" size="0.006 0.004" pos="-0.01 0.01 0.052"/>
      <geom name="brick_stud_4" type="cylinder" size="0.006 0.004" pos="-0.03 0.01 0.052"/>
      <geom name="brick_stud_5" type="cylinder" size="0.006 0.004" pos="0.03 -0.01 0.052"/>
      <geom name="brick_stud_6" type="cylinder" size="0.006 0.004" pos="0.01 -0.01 0.052"/>
      <geom name="brick_stud_7" type="cylinder" size="0.006 0.004" pos="-0.01 -0.01 0.052"/>
      <geom name="brick_stud_8" type="cylinder" size="0.006 0.004" pos="-0.03 -0.01 0.052"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- arm folded up, tool pointing down ~0.73 m above the table; objects settled on the table
         (heights include the contact penetration, so they start at rest) -->
    <key name="home"
         qpos="0 -2.8 2.6 -1.3707963267948966 1.5707963267948966 0
               0.3 -0.3 0.034831 1 0 0 0
               -0.3 -0.3 -0.000007 1 0 0 0
               0.3 0.35 -0.000108 1 0 0 0"
         ctrl="0 -2.8 2.6 -1.3707963267948966 1.5707963267948966 0"/>
  </keyframe>
</mujoco>
