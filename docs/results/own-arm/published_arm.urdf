<?xml version="1.0"?>
<!--
  A planar two-link arm moving in a horizontal plane, written by satrise-drake
  (PlanarTwoLinkArm, planar_arm_urdf).

  Both joint axes are vertical (+z), so gravity (-z) does no work. Links point along +x.
  In the closed form M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]
      p1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2 = 3.473 kg m^2
      p2 = m2 lc2^2 + I2                         = 0.196 kg m^2
      p3 = m2 l1 lc2                             = 0.242 kg m^2
  and max_q ||M(q)|| = 4.00734 kg m^2 (the bound footnote 9 needs).
  Link 1: m1 = 4 kg, l1 = 0.4 m, lc1 = 0.15 m, I1 = 2.787 kg m^2
  Link 2: m2 = 2.5 kg, l2 = 0.35 m, lc2 = 0.242 m, I2 = 0.04959 kg m^2
  (Ii about the link's centre of mass and the joint axis; lci from the joint along the link.)
  The joints are continuous (no position limits); each has an actuator, no effort limit (a scenario of the arm
  states its torque_limits_nm).
-->
<robot name="planar_two_link_arm">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link1_blue"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="link2_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="motor_dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="world"/>

  <link name="base">
    <visual>
      <origin xyz="0 0 -0.06"/>
      <geometry><cylinder radius="0.09" length="0.08"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>
  <joint name="base_weld" type="fixed">
    <parent link="world"/>
    <child link="base"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.2787" ixy="0" ixz="0" iyy="2.64765" iyz="0" izz="2.787"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0"/>
      <geometry><box size="0.4 0.06 0.03"/></geometry>
      <material name="link1_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.05"/></geometry>
      <material name="motor_dark"/>
    </visual>
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.242 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.004959" ixy="0" ixz="0" iyy="0.0471105" iyz="0" izz="0.04959"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0.04"/>
      <geometry><box size="0.35 0.049 0.0245"/></geometry>
      <material name="link2_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
      <material name="motor_dark"/>
    </visual>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <transmission type="SimpleTransmission" name="joint1_transmission">
    <actuator name="joint1_motor"/>
    <joint name="joint1"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="joint2_transmission">
    <actuator name="joint2_motor"/>
    <joint name="joint2"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
