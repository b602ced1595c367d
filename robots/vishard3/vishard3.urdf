<?xml version="1.0"?>
<!--
  ViSHaRD3 (Virtual Scenario Haptic Rendering Device, TU München), as RECONSTRUCTED for Invar.
  The paper (Scheint, Wolff, Buss) gives the kinematic structure, the drives and the torque limits,
  but no geometry or mass properties; every length, mass and inertia below is a plausible choice,
  explained in README.md beside this file. Units: m, kg, kg·m², rad, N·m.
-->
<robot name="vishard3">
  <material name="grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="black"><color rgba="0.10 0.10 0.10 1"/></material>

  <!-- Pedestal, fixed to the world. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.0762" ixy="0" ixz="0" iyy="0.0762" iyz="0" izz="0.0324"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.30"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.30"/></geometry>
    </collision>
  </link>

  <!-- Joint 1: base rotation about the vertical axis. -->
  <joint name="base_yaw" type="revolute">
    <origin xyz="0 0 0.30" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="turret"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="11" velocity="8"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.004850" ixy="0" ixz="0" iyy="0.004850" iyz="0" izz="0.004900"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.12"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- Joint 2: shoulder, horizontal axis; positive angles raise the arm. -->
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <parent link="turret"/>
    <child link="upper_arm"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.4" upper="1.4" effort="11" velocity="8"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000333" ixy="0" ixz="0" iyy="0.006167" iyz="0" izz="0.006167"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.30 0.05 0.05"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.30 0.05 0.05"/></geometry>
    </collision>
  </link>

  <!-- Joint 3: elbow, parallel to the shoulder. -->
  <joint name="elbow" type="revolute">
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="2.6" effort="11" velocity="8"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000133" ixy="0" ixz="0" iyy="0.003333" iyz="0" izz="0.003333"/>
    </inertial>
    <visual>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <geometry><box size="0.28 0.04 0.04"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <geometry><box size="0.28 0.04 0.04"/></geometry>
    </collision>
  </link>

  <!-- JR3 6-axis force/torque sensor at the end of the forearm (fixed). -->
  <joint name="ft_mount" type="fixed">
    <origin xyz="0.28 0 0" rpy="0 0 0"/>
    <parent link="forearm"/>
    <child link="ft_sensor"/>
  </joint>

  <link name="ft_sensor">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000200" ixy="0" ixz="0" iyy="0.000119" iyz="0" izz="0.000119"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry>
    </collision>
  </link>

  <!-- Fixed end effector (handle); the tool frame's origin is the controlled point. -->
  <joint name="tool_mount" type="fixed">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="ft_sensor"/>
    <child link="tool"/>
  </joint>

  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000025" ixy="0" ixz="0" iyy="0.000025" iyz="0" izz="0.000025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
</robot>
