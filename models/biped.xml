<!--
  The biped of robot.xml as the walking scenarios run it, with its standing pose as a keyframe.
-->
<mujoco model="fipm_biped">
  <include file="robot.xml"/>
  <!-- The standing pose every run starts from (stand.z0 = walk.z0 = 0.70 m: trunk COM 0.77 m
       above the floor, knees bent 0.6292 rad), for viewers: mujoco-simulate's "Load key".
       tests/model.rs checks it against the pose the co-simulation computes. -->
  <keyframe>
    <key name="stand" qpos="0 -0.082 0  -0.3146 0.6292 -0.3146  -0.3146 0.6292 -0.3146"/>
  </keyframe>
</mujoco>
