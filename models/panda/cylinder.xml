<!-- The Panda scene with a thin standing cylinder (radius 1.2 cm, 6 cm tall), the thesis's
     fine-tuning object of Fig A.3 (b, c). -->
<mujoco model="panda_cylinder">
  <include file="scene.xml"/>
  <worldbody>
    <body name="object" pos="0 0 0.03">
      <freejoint name="object"/>
      <geom name="object" type="cylinder" size="0.012 0.03" mass="0.05" rgba=".2 .4 .9 1"
            contype="2" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </body>
  </worldbody>
</mujoco>
