<!-- The Panda scene shared by the Panda envs: the robot on a table (its top at z = 0, the robot's
     base at x = -0.6, as panda-gym lays it out), a target marker (a mocap body with a site: it
     never collides) and the cameras. PandaReach-v0 loads it as it is; the object files
     (block.xml, cylinder.xml, small_box.xml) include it and add their object. Collision bits:
     robot contype 1 / conaffinity 2, table and object 2 / 3, so the robot never collides with
     itself and everything else collides with everything. -->
<mujoco model="panda_scene">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="10"/>
  <visual><quality shadowsize="2048"/><global offwidth="1024" offheight="1024"/></visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1=".25 .27 .3" rgb2=".18 .2 .22"
             width="64" height="64"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <material name="table" rgba=".55 .45 .35 1"/>
  </asset>
  <include file="panda.xml"/>
  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true" diffuse=".7 .7 .7"/>
    <light pos="1 -1 1.5" dir="-1 1 -1" diffuse=".3 .3 .3"/>
    <geom name="floor" type="plane" pos="0 0 -0.4" size="3 3 0.1" material="floor" contype="2"
          conaffinity="3"/>
    <geom name="table" type="box" pos="-0.3 0 -0.2" size="0.55 0.35 0.2" material="table"
          contype="2" conaffinity="3"/>
    <body name="target" mocap="true" pos="0 0 0.05">
      <site name="target" type="sphere" size="0.02" rgba=".1 .9 .2 .5"/>
    </body>
    <camera name="front" pos="1.1 0 0.55" xyaxes="0 1 0 -0.45 0 0.9" fovy="50"/>
    <camera name="side" pos="-0.2 -1.3 0.6" xyaxes="1 0 0 0 0.42 0.9" fovy="50"/>
  </worldbody>
</mujoco>
