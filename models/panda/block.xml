<!-- The Panda scene with the default object: a 4 cm cube (panda-gym's block size) of 0.1 kg. -->
<mujoco model="panda_block">
  <include file="scene.xml"/>
  <worldbody>
    <body name="object" pos="0 0 0.02">
      <freejoint name="object"/>
      <geom name="object" type="box" size="0.02 0.02 0.02" mass="0.1" rgba=".9 .3 .2 1"
            contype="2" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </body>
  </worldbody>
</mujoco>
