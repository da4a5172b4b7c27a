<?xml version="1.0"?>
<!--
  The planar two-link arm of sroc's built-in robot `planar2`, as a URDF usage example.

  Both joints turn about the base z axis; the arm moves in the base x-y plane. Links 0.5 m and
  0.4 m, masses 2.0 kg and 1.5 kg at mid-link, slender-rod inertias (m a^2/12 about the link's
  y and z axes, 1e-3 kg m^2 about its x axis). URDF link frames sit at the joints (proximal),
  so each centre of mass is at +a/2 along the link's x axis. The fixed joint `tip_joint` puts
  the frame `tip` at the end of link 2; sroc merges it into the tool transform and, by default,
  makes `tip` (the end of the chain) the control point.

  URDF has no gravity: load it with UrdfOptions { gravity: [0, -9.81, 0], .. } to reproduce
  `planar2`, e.g.  sroc_io::load_urdf(path, &UrdfOptions { gravity: [0.0, -9.81, 0.0], control_link: None })
-->
<robot name="planar2">
  <link name="base_link"/>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="1e-3" iyy="0.041666666666666664" izz="0.041666666666666664" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="forearm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="1e-3" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="tip"/>

  <!-- continuous: no position limits; velocity="0" means no velocity limit for sroc -->
  <joint name="shoulder" type="continuous">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" velocity="0"/>
  </joint>

  <joint name="elbow" type="continuous">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" velocity="0"/>
  </joint>

  <joint name="tip_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
