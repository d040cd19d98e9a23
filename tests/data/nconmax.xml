<!-- The biped with a contact buffer too small for its feet (each box sole makes 4 contacts
     with the floor): a run must fail naming the full buffer, not drop contacts silently. -->
<mujoco model="fipm_biped_nconmax">
  <include file="../../models/robot.xml"/>
  <size nconmax="2"/>
</mujoco>
