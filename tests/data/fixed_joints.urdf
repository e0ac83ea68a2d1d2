<?xml version="1.0"?>
<!-- Test fixture for tests/unit/test_urdf.cpp: three movable joints (revolute,
     continuous with an unnormalised axis, prismatic) with fixed joints folded in:
     a fixed base offset (the base's mass is fixed to the world), a fixed
     extension of link1 with its own mass, a camera fixed to link2 off the path
     (the tree branches at link2), a hand with its own mass fixed after the last
     movable joint and a massless tool point (tcp) below it, and a movable
     finger off the path (left out with a warning). -->
<robot name="fixed_joints_fixture">
  <link name="world"/>
  <joint name="base_offset" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0 0 0.5"/>
  </joint>
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.02 0.1" rpy="0.2 -0.1 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0015" izz="0.015"/>
    </inertial>
  </link>
  <joint name="l1_extension" type="fixed">
    <parent link="link1"/>
    <child link="link1b"/>
    <origin xyz="0 0.05 0.3" rpy="0.3 0.2 0.1"/>
  </joint>
  <link name="link1b">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="link1b"/>
    <child link="link2"/>
    <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 2 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.002" ixy="0.0003" ixz="0" iyy="0.012" iyz="0" izz="0.012"/>
    </inertial>
  </link>
  <joint name="camera_mount" type="fixed">
    <parent link="link2"/>
    <child link="camera"/>
    <origin xyz="0.05 0.04 0.02" rpy="1.0 0 0"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0.4 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.2"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="hand_mount" type="fixed">
    <parent link="link3"/>
    <child link="hand"/>
    <origin xyz="0.1 0 0" rpy="0 0 -0.4"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.02 0.01 0.03" rpy="0.5 0.1 -0.2"/>
      <mass value="0.7"/>
      <inertia ixx="0.003" ixy="0.0002" ixz="0" iyy="0.002" iyz="-0.0001" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="hand"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="hand"/>
    <child link="finger"/>
    <origin xyz="0 0.02 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
