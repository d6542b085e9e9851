<!-- Franka Emika Panda, written for surgym from Franka's published modified-DH (Craig) table and
     joint limits (see third_party_notes.md); geometry is our own capsules and boxes.

     Body i is DH frame i. Its pose in frame i-1 is RotX(alpha) TransX(a) TransZ(d) of table row i:
     pos = (a, -sin(alpha) d, cos(alpha) d), quat = rotation by alpha about x; the joint turns about
     the body's z axis. Row: a, d, alpha.
       1: 0, 0.333, 0         2: 0, 0, -pi/2        3: 0, 0.316, pi/2      4: 0.0825, 0, pi/2
       5: -0.0825, 0.384, -pi/2                     6: 0, 0, pi/2          7: 0.088, 0, pi/2
       flange: 0, 0.107, 0 (the hand is mounted on it turned -pi/4 about z, as Franka's hand is)
     The tool centre point (site "ee") lies 0.1034 m along the hand's z axis, between the finger
     pads (which reach 1 cm below it). Only the hand, the fingers and link 7 collide (with the
     table and the object): the arm links are drawn, not collided, which keeps the contact
     search small.

     Actuation: joint position servos (Franka's joint impedance stiffness) with joint damping as
     the derivative term and rotor armature; the env adds gravity compensation, as Franka's own
     controller does. The two fingers are coupled by an equality constraint and driven by one
     position servo. -->
<mujoco model="panda">
  <compiler angle="radian"/>
  <default>
    <default class="panda">
      <joint type="hinge" axis="0 0 1" limited="true" armature="0.1"/>
      <geom contype="0" conaffinity="0" rgba=".92 .92 .95 1"/>
      <default class="panda_collision">
        <geom contype="1" conaffinity="2" condim="3" friction="1 0.005 0.0001"/>
      </default>
      <default class="panda_pad">
        <geom contype="1" conaffinity="2" condim="4" friction="1.5 0.01 0.001" rgba=".2 .2 .2 1"
              solimp="0.95 0.99 0.001" solref="0.004 1"/>
      </default>
      <default class="panda_finger">
        <joint type="slide" range="0 0.04" armature="0.05" damping="20"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" pos="-0.6 0 0" childclass="panda">
      <geom type="cylinder" size="0.07 0.1" pos="0 0 0.1" mass="0.63"/>
      <body name="link1" pos="0 0 0.333">
        <joint name="joint1" range="-2.8973 2.8973" damping="50"/>
        <geom type="capsule" fromto="0 0 -0.12 0 0 0" size="0.06" mass="4.97"/>
        <body name="link2" quat="0.70710678118654752 -0.70710678118654752 0 0">
          <joint name="joint2" range="-1.7628 1.7628" damping="50"/>
          <geom type="cylinder" size="0.06 0.06" mass="0.3"/>
          <geom type="capsule" fromto="0 0 0 0 -0.2 0" size="0.06" mass="0.35"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678118654752 0.70710678118654752 0 0">
            <joint name="joint3" range="-2.8973 2.8973" damping="50"/>
            <geom type="capsule" fromto="0 0 -0.12 0 0 0" size="0.055" mass="2.5"/>
            <geom type="capsule" fromto="0 0 0 0.0825 0 0" size="0.055" mass="0.73"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678118654752 0.70710678118654752 0 0">
              <joint name="joint4" range="-3.0718 -0.0698" damping="50"/>
              <geom type="cylinder" size="0.055 0.06" mass="0.6"/>
              <geom type="capsule" fromto="0 0 0 -0.0825 0 0" size="0.055" mass="0.99"/>
              <geom type="capsule" fromto="-0.0825 0.06 0 -0.0825 0.3 0" size="0.05" mass="2.0"/>
              <body name="link5" pos="-0.0825 0.384 0"
                    quat="0.70710678118654752 -0.70710678118654752 0 0">
                <joint name="joint5" range="-2.8973 2.8973" damping="20"/>
                <geom type="cylinder" size="0.05 0.05" mass="1.23"/>
                <body name="link6" quat="0.70710678118654752 0.70710678118654752 0 0">
                  <joint name="joint6" range="-0.0175 3.7525" damping="20"/>
                  <geom type="cylinder" size="0.05 0.05" mass="1.0"/>
                  <geom type="capsule" fromto="0 0 0 0.088 0 0" size="0.045" mass="0.67"/>
                  <body name="link7" pos="0.088 0 0"
                        quat="0.70710678118654752 0.70710678118654752 0 0">
                    <joint name="joint7" range="-2.8973 2.8973" damping="10"/>
                    <geom class="panda_collision" type="cylinder" size="0.045 0.045" pos="0 0 0.055"
                          mass="0.74"/>
                    <body name="hand" pos="0 0 0.107" quat="0.92387953251128676 0 0 -0.38268343236508977">
                      <geom class="panda_collision" type="box" size="0.025 0.1 0.03" pos="0 0 0.03"
                            mass="0.73"/>
                      <site name="ee" pos="0 0 0.1034" size="0.005" rgba="1 0 0 1"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <joint name="finger_left" class="panda_finger" axis="0 1 0"/>
                        <geom type="box" size="0.01 0.006 0.018" pos="0 0.012 0.018" mass="0.01"/>
                        <geom class="panda_pad" type="box" size="0.009 0.004 0.016"
                              pos="0 0.004 0.039" mass="0.005"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584">
                        <joint name="finger_right" class="panda_finger" axis="0 -1 0"/>
                        <geom type="box" size="0.01 0.006 0.018" pos="0 -0.012 0.018" mass="0.01"/>
                        <geom class="panda_pad" type="box" size="0.009 0.004 0.016"
                              pos="0 -0.004 0.039" mass="0.005"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <joint name="fingers_coupled" joint1="finger_right" joint2="finger_left" polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <position name="joint1" joint="joint1" kp="600" ctrllimited="true" ctrlrange="-2.8973 2.8973"/>
    <position name="joint2" joint="joint2" kp="600" ctrllimited="true" ctrlrange="-1.7628 1.7628"/>
    <position name="joint3" joint="joint3" kp="600" ctrllimited="true" ctrlrange="-2.8973 2.8973"/>
    <position name="joint4" joint="joint4" kp="600" ctrllimited="true" ctrlrange="-3.0718 -0.0698"/>
    <position name="joint5" joint="joint5" kp="250" ctrllimited="true" ctrlrange="-2.8973 2.8973"/>
    <position name="joint6" joint="joint6" kp="150" ctrllimited="true" ctrlrange="-0.0175 3.7525"/>
    <position name="joint7" joint="joint7" kp="50" ctrllimited="true" ctrlrange="-2.8973 2.8973"/>
    <position name="fingers" joint="finger_left" kp="1000" ctrllimited="true" ctrlrange="0 0.04"
              forcelimited="true" forcerange="-70 70"/>
  </actuator>
</mujoco>
