<!-- The da Vinci PSM (patient side manipulator) with a Large Needle Driver, for the tissue scenes.
     Include it inside the scene's <worldbody> (<include file="psm.xml"/>) beside a site
     "psm_rcm" that places the remote centre of motion (z: the shaft's direction at zero yaw and
     pitch is -z). envs/tissue/psm_arm.h poses the bodies from the dVRK's kinematics
     (envs/tissue/psm_kinematics.h, docs/psm.md); their initial poses here are placeholders.

     Every body is a top-level mocap body (MuJoCo 2.2.2 moves only those kinematically), and its
     frame is a frame of the kinematic chain:
       psm_stage     the RCM, oriented as DH frame 3 (yaw and pitch; z along the shaft into the
                     patient, x in the plane of the arm): the insertion stage and the cannula
       psm_carriage  DH frame 3 (plus insertion): the instrument's housing, at the shaft's end
       psm_shaft     DH frame 4 (plus roll; origin at the wrist-pitch axis): the 8 mm shaft
       psm_wrist     DH frame 5 (plus wrist pitch; x towards the yaw axis, 9.1 mm away)
       psm_jaw_a/b   DH frame 6 (plus wrist yaw) turned by +/- half the jaw angle about the yaw
                     axis (z); each jaw runs along its y
       psm_tool_tip  the tool-tip frame (z along the jaws); site psm_tip at the jaws' tip point

     Geom groups: 1 = the instrument (shaft, wrist, jaws), which collides; 2 = the arm's visual
     (stage, cannula, housing, pins), which never collides. Collision: the instrument's geoms have
     contype 2, conaffinity 1, so they touch every geom whose contype has bit 1 (MuJoCo's default
     contype 1, e.g. the fat's) and never one another. As mocap bodies they count as static: no
     contact is made with geoms of other static bodies (the kidney, the anatomy). The jaws are
     1.2 mm thin boxes so that a held grasp does not press them apart. Sizes in metres. -->
<mujoco>
  <body name="psm_stage" mocap="true">
    <geom name="psm_cannula" type="cylinder" fromto="0 0 -0.09 0 0 0.015" size="0.0055"
          group="2" contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
    <geom name="psm_cannula_mount" type="box" pos="0.025 0 -0.085" size="0.025 0.012 0.008"
          group="2" contype="0" conaffinity="0" rgba="0.85 0.85 0.88 1"/>
    <geom name="psm_rail" type="box" pos="0.045 0 -0.32" size="0.01 0.018 0.2"
          group="2" contype="0" conaffinity="0" rgba="0.85 0.85 0.88 1"/>
    <geom name="psm_rail_head" type="box" pos="0.06 0 -0.53" size="0.03 0.03 0.015"
          group="2" contype="0" conaffinity="0" rgba="0.85 0.85 0.88 1"/>
  </body>
  <body name="psm_carriage" mocap="true">
    <geom name="psm_housing" type="box" pos="0.018 0 -0.035" size="0.028 0.022 0.035"
          group="2" contype="0" conaffinity="0" rgba="0.92 0.92 0.94 1"/>
  </body>
  <body name="psm_shaft" mocap="true">
    <geom name="psm_shaft" type="capsule" fromto="0 0 -0.4162 0 0 -0.006" size="0.004"
          group="1" contype="2" conaffinity="1" friction="0.5 0.005 0.0001"
          rgba="0.15 0.15 0.17 1"/>
  </body>
  <body name="psm_wrist" mocap="true">
    <geom name="psm_wrist" type="capsule" fromto="-0.0015 0 0 0.0091 0 0" size="0.0034"
          group="1" contype="2" conaffinity="1" friction="0.5 0.005 0.0001"
          rgba="0.72 0.72 0.75 1"/>
    <geom name="psm_pitch_pin" type="cylinder" fromto="0 0 -0.0038 0 0 0.0038" size="0.0012"
          group="2" contype="0" conaffinity="0" rgba="0.4 0.4 0.42 1"/>
    <geom name="psm_yaw_pin" type="cylinder" fromto="0.0091 -0.0038 0 0.0091 0.0038 0"
          size="0.0012" group="2" contype="0" conaffinity="0" rgba="0.4 0.4 0.42 1"/>
  </body>
  <body name="psm_jaw_a" mocap="true">
    <geom name="psm_jaw_a" type="box" pos="-0.0006 0.0051 0" size="0.0006 0.0051 0.0014"
          group="1" contype="2" conaffinity="1" friction="0.5 0.005 0.0001"
          rgba="0.78 0.78 0.8 1"/>
  </body>
  <body name="psm_jaw_b" mocap="true">
    <geom name="psm_jaw_b" type="box" pos="0.0006 0.0051 0" size="0.0006 0.0051 0.0014"
          group="1" contype="2" conaffinity="1" friction="0.5 0.005 0.0001"
          rgba="0.78 0.78 0.8 1"/>
  </body>
  <body name="psm_tool_tip" mocap="true">
    <site name="psm_tip" type="sphere" size="0.001" group="3" rgba="1 0.2 0.2 1"/>
  </body>
</mujoco>
