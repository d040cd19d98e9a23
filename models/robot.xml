<!--
  Planar hydraulic biped of Li et al. 2016 (FIPM paper), for MuJoCo 2.2.2: the robot alone.
  biped.xml (the robot and its standing keyframe) and dumbbell.xml include it.
  Every number here is listed, with its unit and reason, in models/README.md.
  The controller reads link lengths, foot extent, masses and cylinder sizes from this file
  (src/robot.rs); change them here, not in Rust.

  Conventions: x forward, z up, all hinges about +y, so a positive angle tips the distal link
  forward at the top (pitch forward), as in the paper's eq. 31:
    body pitch  = pitch hinge of the bracket,
    hip  angle  = thigh relative to body (negative: thigh swung forward),
    knee angle  = calf relative to thigh (positive: knee bent forward, 0: straight),
    ankle angle = foot relative to calf (foot flat when ankle = -(pitch + hip + knee)).
  With all joints at 0 the legs hang straight and the soles are 0.05 m above the floor.
-->
<mujoco model="fipm_biped">
  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>
  <!-- cone="elliptic": MuJoCo's pyramidal cone softens a contact's normal direction with the
       square of the friction coefficient (at 5 x the friction the feet sank through the
       floor); the elliptic cone does not, and costs no measurable time here. -->
  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81" cone="elliptic"/>
  <size nconmax="64" njmax="256"/>

  <default>
    <joint type="hinge" axis="0 1 0" limited="true" damping="0.5" armature="0.01"/>
    <!-- contype 2 / conaffinity 1: the robot touches the world (contype 1) but not itself,
         so the legs, which share one plane, pass through each other as the real legs pass
         beside each other. -->
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" rgba="0.6 0.6 0.65 1"/>
    <site type="sphere" size="0.008" rgba="1 0.3 0.2 1"/>
    <!-- Hydraulic servo cylinder acting through a fixed moment arm (gear, m): ctrl is the
         commanded load pressure (Pa), the filter is the servo valve (timeconst, s), area is the
         piston area (m^2), forcerange = area x supply pressure (21 MPa), bias2 is the viscous
         leakage (N per m/s of rod speed). -->
    <cylinder timeconst="0.002" area="5e-4" gear="0.05" bias="0 0 -4000"
              ctrllimited="true" ctrlrange="-21e6 21e6" forcelimited="true" forcerange="-10500 10500"/>
    <!-- The ground (the floor; the stones scene's stones): its contact parameters are the
         contact's (solmix 1000 against the robot's 1), so a foot meets what the ground is and
         [snow] edits one place. solref in MuJoCo's direct form (-stiffness -damping):
         stiffness 2770 = 1 / (0.95 x 0.02)^2, the normal stiffness of MuJoCo's default
         contact (time constant 0.02 s, damping ratio 1, solimp's dmax 0.95); damping
         1404 = 2 / (0.95 x 0.0015), the default's form at 0.0015 s = 3 x the timestep. A
         friction row has no stiffness, only this damping, and at the default's 105 every
         landing foot crept. MuJoCo 2.2.2 gives the friction rows no damping of their own, so
         the normal one is this large too; solimp lets a landing in gently all the same: the
         impedance rises from 0.5 at first touch to MuJoCo's 0.95 over the first 2 mm of
         penetration (at MuJoCo's 0.9 from the first touch a foot landing on a stone's edge
         threw the robot up for 0.12 s). models/README.md, "Ground". -->
    <default class="ground">
      <geom contype="1" conaffinity="3" solref="-2770 -1404" solimp="0.5 0.95 0.002" solmix="1000"/>
    </default>
  </default>

  <!-- Rendering only (fipm render): a lit scene on a light sky. -->
  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.85 0.85 0.85" rgb2="0.7 0.7 0.7"/>
    <texture name="sky" type="skybox" builtin="gradient" width="256" height="256" rgb1="0.95 0.97 1" rgb2="0.7 0.78 0.88"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light pos="0 -3 3" dir="0 1 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" class="ground" type="plane" size="20 2 0.1" material="grid"/>

    <!-- The trunk frame origin is the hip axis. The bracket gives it slide x, slide z and
         pitch; at qpos = 0 the hip is 0.772 m above the floor (legs straight, soles 0.05 m up). -->
    <body name="body" pos="0 0 0.772">
      <joint name="root_x" type="slide" axis="1 0 0" limited="false" damping="0" armature="0"/>
      <joint name="root_z" type="slide" axis="0 0 1" limited="false" damping="0" armature="0"/>
      <joint name="root_pitch" type="hinge" axis="0 1 0" limited="false" damping="0" armature="0"/>
      <!-- Pump, accumulator and valve block sit low: trunk COM 0.08 m above the hip (l_h). -->
      <inertial pos="0 0 0.08" mass="49" diaginertia="1.1 1.27 0.9"/>
      <geom name="body_block" type="box" pos="0 0 0.08" size="0.14 0.12 0.10" rgba="0.3 0.4 0.6 1"/>
      <geom name="body_frame" type="box" pos="0 0 0.45" size="0.08 0.10 0.128" rgba="0.4 0.5 0.7 1"/>
      <!-- The frame's spine between the block and the upper frame, drawn only: no contact
           (contype 0), no mass (the body's <inertial> above gives it all). -->
      <geom name="body_spine" type="capsule" pos="0 0 0.251" size="0.035 0.071"
            contype="0" conaffinity="0" rgba="0.4 0.5 0.7 1"/>
      <site name="com" pos="0 0 0.08" size="0.02"/>
      <site name="imu" pos="0 0 0.08" size="0.015" rgba="0.2 1 0.2 1"/>
      <site name="top" pos="0 0 0.578" size="0.01"/>

      <body name="thigh_L" pos="0 0.09 0">
        <joint name="hip_L" range="-1.8 1.2"/>
        <inertial pos="-0.053 0 -0.163" mass="3.5" diaginertia="0.031 0.031 0.004"/>
        <geom name="thigh_L" type="capsule" fromto="0 0 0 0 0 -0.326" size="0.035"/>
        <body name="calf_L" pos="0 0 -0.326">
          <joint name="knee_L" range="0 2.4"/>
          <inertial pos="-0.053 0 -0.163" mass="2.5" diaginertia="0.022 0.022 0.002"/>
          <geom name="calf_L" type="capsule" fromto="0 0 0 0 0 -0.326" size="0.03"/>
          <body name="foot_L" pos="0 0 -0.326">
            <joint name="ankle_L" range="-0.56 0.56"/>
            <inertial pos="0 0 -0.035" mass="2.0" diaginertia="0.002 0.0036 0.004"/>
            <geom name="foot_L" type="box" pos="0 0 -0.035" size="0.1 0.05 0.035" rgba="0.25 0.25 0.25 1"/>
            <!-- Support region read by the controller: heel and toe edges of the sole. -->
            <site name="heel_L" pos="-0.1 0 -0.07"/>
            <site name="toe_L" pos="0.1 0 -0.07"/>
            <site name="sole_L" type="box" pos="0 0 -0.07" size="0.101 0.051 0.01" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>

      <body name="thigh_R" pos="0 -0.09 0">
        <joint name="hip_R" range="-1.8 1.2"/>
        <inertial pos="-0.053 0 -0.163" mass="3.5" diaginertia="0.031 0.031 0.004"/>
        <geom name="thigh_R" type="capsule" fromto="0 0 0 0 0 -0.326" size="0.035"/>
        <body name="calf_R" pos="0 0 -0.326">
          <joint name="knee_R" range="0 2.4"/>
          <inertial pos="-0.053 0 -0.163" mass="2.5" diaginertia="0.022 0.022 0.002"/>
          <geom name="calf_R" type="capsule" fromto="0 0 0 0 0 -0.326" size="0.03"/>
          <body name="foot_R" pos="0 0 -0.326">
            <joint name="ankle_R" range="-0.56 0.56"/>
            <inertial pos="0 0 -0.035" mass="2.0" diaginertia="0.002 0.0036 0.004"/>
            <geom name="foot_R" type="box" pos="0 0 -0.035" size="0.1 0.05 0.035" rgba="0.25 0.25 0.25 1"/>
            <site name="heel_R" pos="-0.1 0 -0.07"/>
            <site name="toe_R" pos="0.1 0 -0.07"/>
            <site name="sole_R" type="box" pos="0 0 -0.07" size="0.101 0.051 0.01" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <cylinder name="hip_L" joint="hip_L"/>
    <cylinder name="knee_L" joint="knee_L"/>
    <cylinder name="ankle_L" joint="ankle_L"/>
    <cylinder name="hip_R" joint="hip_R"/>
    <cylinder name="knee_R" joint="knee_R"/>
    <cylinder name="ankle_R" joint="ankle_R"/>
  </actuator>

  <sensor>
    <!-- Cylinder displacement (rod position = gear x joint angle, m) and force (N). -->
    <actuatorpos name="disp_hip_L" actuator="hip_L"/>
    <actuatorpos name="disp_knee_L" actuator="knee_L"/>
    <actuatorpos name="disp_ankle_L" actuator="ankle_L"/>
    <actuatorpos name="disp_hip_R" actuator="hip_R"/>
    <actuatorpos name="disp_knee_R" actuator="knee_R"/>
    <actuatorpos name="disp_ankle_R" actuator="ankle_R"/>
    <actuatorfrc name="force_hip_L" actuator="hip_L"/>
    <actuatorfrc name="force_knee_L" actuator="knee_L"/>
    <actuatorfrc name="force_ankle_L" actuator="ankle_L"/>
    <actuatorfrc name="force_hip_R" actuator="hip_R"/>
    <actuatorfrc name="force_knee_R" actuator="knee_R"/>
    <actuatorfrc name="force_ankle_R" actuator="ankle_R"/>
    <!-- Foot contact sensors: total normal force through the sole (N). -->
    <touch name="touch_L" site="sole_L"/>
    <touch name="touch_R" site="sole_R"/>
    <!-- Inertial sensor on the trunk. -->
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>
</mujoco>
