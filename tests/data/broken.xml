<mujoco model="broken">
  <worldbody>
    <body name="b">
      <geom type="sphere" size="0.1"/>
  </worldbody>
</mujoco>
