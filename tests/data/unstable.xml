<!-- Deliberately unstable: an absurdly stiff spring integrated with a 0.1 s explicit step
     grows by orders of magnitude each step until MuJoCo flags the state. -->
<mujoco model="unstable">
  <option timestep="0.1" integrator="Euler"/>
  <worldbody>
    <body name="b">
      <joint name="spring" type="slide" axis="1 0 0" stiffness="1e9" damping="0"/>
      <geom type="sphere" size="0.1" mass="1"/>
    </body>
  </worldbody>
</mujoco>
