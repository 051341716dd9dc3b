<?xml version="1.0"?>
<!--
  A planar two-link direct-drive arm moving in a horizontal plane (section VI of
  Fischer, Kan, Kamalapurkar and Dixon, IEEE TAC 2014).

  Both joint axes are vertical (+z), so gravity (-z) does no work. Links point along +x.
  The inertial numbers are chosen so that, in the closed form of the paper's authors'
  model, M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]] with
      p1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2 = 1.05 kg m^2
      p2 = m2 lc2^2 + I2                         = 0.09 kg m^2
      p3 = m2 l1 lc2                             = 0.01 kg m^2
  and ||M(q)|| <= 1.08 for every q, inside the bound 1.15 of footnote 9.
  Link 1 (4 kg, l1 = 0.40 m) carries the large rotor of the base direct-drive motor, hence
  its rotational inertia about its centre of mass (0.47 kg m^2). Link 2 (2.5 kg) holds the
  elbow rotor and is counterbalanced about the elbow (lc2 = 0.01 m), which keeps the
  coupling p3 small: with gamma1_2 = 13 rad/s^2 the elbow can only be held if joint 1's
  friction, turned into elbow acceleration by M^-1(q), stays inside that authority.
  The joints are continuous (no position limits); each has an actuator, its effort limit
  the paper's torque limit.
-->
<robot name="two_link_arm">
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
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.45" iyz="0" izz="0.47"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0"/>
      <geometry><box size="0.40 0.06 0.03"/></geometry>
      <material name="link1_blue"/>
    </visual>
    <visual>
      <geometry><cylinder radius="0.07" length="0.05"/></geometry>
      <material name="motor_dark"/>
    </visual>
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <!-- The paper's amplifier limit |tau_1| <= 60 N m (section VI). -->
    <limit effort="60"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.085" iyz="0" izz="0.08975"/>
    </inertial>
    <visual>
      <origin xyz="0.115 0 0.04"/>
      <geometry><box size="0.47 0.05 0.025"/></geometry>
      <material name="link2_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
      <material name="motor_dark"/>
    </visual>
    <visual>
      <origin xyz="-0.09 0 0.04"/>
      <geometry><box size="0.06 0.08 0.04"/></geometry>
      <material name="motor_dark"/>
    </visual>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.40 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- |tau_2| <= 15 N m. -->
    <limit effort="15"/>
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
