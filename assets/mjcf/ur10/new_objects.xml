<!--
  Two objects that are not in the push study, for learning to push objects no model has seen. They are added
  to the push cell (lfd.sim.ur10_scene.load_push_cell) only when one of them is chosen, so the study's scene,
  and every result made in it, stays as it is:
  - a tall green can (6 cm across, 14 cm tall, light): tall enough to topple;
  - a low cyan slab (14 x 8 x 4 cm) with a grippy base: friction 0.75, above the wood's 0.4, so on wood the
    slab decides (MuJoCo takes the larger friction of a contact pair), and it slides and turns.
  Colours pass only their own RGB filters (green R<80 G>90 B<100, cyan R<60 G>90 B>120).
  Body origins on the table top; the bodies start at their parking spots (lfd.sim.ur10_scene.PARKING).
-->
<mujoco model="ur10_new_objects">
  <default>
    <default class="can">
      <geom contype="1" conaffinity="3" condim="4" friction="0.3 0.005 0.0" rgba="0.1 0.65 0.2 1"/>
    </default>
    <default class="slab">
      <geom contype="1" conaffinity="3" condim="3" friction="0.75 0.005 0.0" rgba="0.0 0.7 0.85 1"/>
    </default>
  </default>
  <worldbody>
    <body name="can" pos="0.82 0.6 0" childclass="can">
      <freejoint name="can_joint"/>
      <geom name="can_geom" type="cylinder" size="0.03 0.07" pos="0 0 0.07" mass="0.08"/>
    </body>
    <body name="slab" pos="0.82 0.0 0" childclass="slab">
      <freejoint name="slab_joint"/>
      <geom name="slab_geom" type="box" size="0.07 0.04 0.02" pos="0 0 0.02" mass="0.09"/>
    </body>
  </worldbody>
</mujoco>
