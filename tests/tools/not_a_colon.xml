<mujoco model="not a colon">
  <worldbody>
    <geom type="sphere" size="0.1"/>
  </worldbody>
</mujoco>
