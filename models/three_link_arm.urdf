<?xml version="1.0"?>
<!--
  The three-link arm of the notebook docs/notebooks/own_diagram.md (which writes the same
  URDF): three uniform links of 0.3 m and 1 kg in a horizontal plane (vertical joint axes,
  so gravity does no work), continuous joints, one actuator each.
-->
<robot name="three_link_arm">
  <link name="world"/>
  <link name="link0">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" iyy="0.0075" izz="0.0075" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0"/>
      <geometry><box size="0.3 0.04 0.04"/></geometry>
      <material name="link"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <visual>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="joint"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="joint0" type="continuous">
    <parent link="world"/>
    <child link="link0"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <transmission type="SimpleTransmission" name="transmission0">
    <actuator name="motor0"/>
    <joint name="joint0"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <link name="link1">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" iyy="0.0075" izz="0.0075" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0"/>
      <geometry><box size="0.3 0.04 0.04"/></geometry>
      <material name="link"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <visual>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="joint"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="joint1" type="continuous">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <transmission type="SimpleTransmission" name="transmission1">
    <actuator name="motor1"/>
    <joint name="joint1"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" iyy="0.0075" izz="0.0075" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0"/>
      <geometry><box size="0.3 0.04 0.04"/></geometry>
      <material name="link"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <visual>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="joint"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <transmission type="SimpleTransmission" name="transmission2">
    <actuator name="motor2"/>
    <joint name="joint2"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
