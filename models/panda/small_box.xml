<!-- The Panda scene with a small box (2.5 cm cube), the thesis's other fine-tuning object
     (Fig A.3 d, e). -->
<mujoco model="panda_small_box">
  <include file="scene.xml"/>
  <worldbody>
    <body name="object" pos="0 0 0.0125">
      <freejoint name="object"/>
      <geom name="object" type="box" size="0.0125 0.0125 0.0125" mass="0.04" rgba=".9 .7 .1 1"
            contype="2" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </body>
  </worldbody>
</mujoco>
