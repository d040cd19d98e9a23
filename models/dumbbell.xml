<!--
  The anti-disturbance experiment of the paper (Figures 13, 14): the biped of robot.xml and a
  10 kg dumbbell hung on a 0.85 m rope just in front of it.

  The rope is a spatial tendon with a length limit (0 .. 0.85 m) between the hook and the
  dumbbell: taut it behaves as a pendulum rod, but unlike a rigid link it goes slack when the
  dumbbell bounces off the body, as a rope does. The dumbbell moves in the robot's plane
  (slide x, slide z), so the impact stays planar like the bracketed robot. It meets the
  robot only through the predefined pairs below (its own contype and conaffinity are 0): a
  spring-damper of a stated restitution, which the scenario sets from [dumbbell]'s
  restitution and contact_time (src/experiment/impact.rs; models/README.md, "Dumbbell").
  The values written here are the defaults' (restitution 0.3, contact time 0.01 s), so the
  file alone behaves as a default run in mujoco-simulate.

  Mass, rope length, pull-up angle and release time are scenario parameters ([dumbbell] in
  the configuration): the scenario rescales this body and places it at the pull-up angle.
-->
<mujoco model="fipm_biped_dumbbell">
  <include file="robot.xml"/>
  <worldbody>
    <!-- Hook 0.85 m above the dumbbell's resting point, which is 0.05 m in front of the
         trunk's front face (x = 0.14) at trunk height. -->
    <site name="hook" pos="0.25 0 1.69" size="0.02" rgba="0.8 0.8 0.2 1"/>
    <body name="dumbbell" pos="0.25 0 0.84">
      <joint name="dumbbell_x" type="slide" axis="1 0 0" limited="false" damping="0" armature="0"/>
      <joint name="dumbbell_z" type="slide" axis="0 0 1" limited="false" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="10" diaginertia="0.02 0.02 0.02"/>
      <geom name="dumbbell" type="sphere" size="0.06" contype="0" conaffinity="0" rgba="0.7 0.2 0.2 1"/>
      <site name="dumbbell_eye" pos="0 0 0" size="0.01"/>
    </body>
  </worldbody>
  <contact>
    <!-- The trunk's block and frame, where it strikes, and the thighs, which it could meet
         once the robot steps back under it. Friction as the robot's geoms (1.0). -->
    <pair geom1="dumbbell" geom2="body_block" condim="3" friction="1 1 0.005 0.0001 0.0001"
          solref="-98696.044 -312.42473" solimp="0.99 0.99 0.001 0.5 2"/>
    <pair geom1="dumbbell" geom2="body_frame" condim="3" friction="1 1 0.005 0.0001 0.0001"
          solref="-98696.044 -312.42473" solimp="0.99 0.99 0.001 0.5 2"/>
    <pair geom1="dumbbell" geom2="thigh_L" condim="3" friction="1 1 0.005 0.0001 0.0001"
          solref="-98696.044 -312.42473" solimp="0.99 0.99 0.001 0.5 2"/>
    <pair geom1="dumbbell" geom2="thigh_R" condim="3" friction="1 1 0.005 0.0001 0.0001"
          solref="-98696.044 -312.42473" solimp="0.99 0.99 0.001 0.5 2"/>
  </contact>
  <tendon>
    <spatial name="rope" limited="true" range="0 0.85" width="0.004" rgba="0.9 0.9 0.9 1">
      <site site="hook"/>
      <site site="dumbbell_eye"/>
    </spatial>
  </tendon>
  <!-- biped.xml's standing pose, the dumbbell hanging at rest (the scenario pulls it up). -->
  <keyframe>
    <key name="stand" qpos="0 -0.082 0  -0.3146 0.6292 -0.3146  -0.3146 0.6292 -0.3146  0 0"/>
  </keyframe>
</mujoco>
