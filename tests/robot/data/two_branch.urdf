<?xml version="1.0"?>
<!-- A test robot: a prismatic lift on a base, then a 6-joint arm with revolute,
     continuous (x, z, tilted axes) and a second prismatic joint, plus a second
     branch (a 2-joint "head") and a wheel that the sub-chain loader must lock. -->
<robot name="two_branch">
  <link name="base"><inertial><origin xyz="0 0 0.1"/><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="torso"><inertial><origin xyz="0.01 0.02 0.2"/><mass value="3"/><inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.12" iyz="0.002" izz="0.05"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0.02 0 0.1"/><mass value="2"/><inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.025" iyz="0" izz="0.015"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0.01 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.02" iyz="0.003" izz="0.02"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0 0.1 0.02"/><mass value="1.2"/><inertia ixx="0.012" ixy="0.002" ixz="0" iyy="0.008" iyz="0" izz="0.011"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.05 0 0.05"/><mass value="0.8"/><inertia ixx="0.004" ixy="0" ixz="0.001" iyy="0.005" iyz="0" izz="0.003"/></inertial></link>
  <link name="l5"><inertial><origin xyz="0 0 0.08"/><mass value="0.6"/><inertia ixx="0.003" ixy="0.0005" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial></link>
  <link name="l6"><inertial><origin xyz="0.01 0.01 0.03"/><mass value="0.4"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0.0001" izz="0.0008"/></inertial></link>
  <link name="tool"/>
  <link name="head1"><inertial><origin xyz="0 0 0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="head2"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <link name="camera"/>
  <link name="wheel"><inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="torso"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="0" upper="0.35" effort="2000" velocity="0.07"/></joint>
  <joint name="j1" type="continuous"><parent link="torso"/><child link="l1"/><origin xyz="0.1 0 0.4" rpy="0 0 0.3"/><axis xyz="0 0 1"/><limit effort="40" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0.05 0.2" rpy="1.5707963 0 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="40" velocity="2"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0" rpy="0 0.2 0"/><axis xyz="0.6 0 0.8"/><limit lower="-0.1" upper="0.1" effort="100" velocity="0.3"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0.2 0" rpy="-0.4 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="20" velocity="3"/></joint>
  <joint name="j5" type="continuous"><parent link="l4"/><child link="l5"/><origin xyz="0.1 0 0.1"/><axis xyz="0.48 0.6 0.64"/><limit effort="10" velocity="3"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0 0 0.15" rpy="0.3 0.2 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l6"/><child link="tool"/><origin xyz="0.02 0 0.1" rpy="0 0.5 0"/></joint>
  <joint name="h1" type="revolute"><parent link="torso"/><child link="head1"/><origin xyz="0 0 0.6"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint>
  <joint name="h2" type="revolute"><parent link="head1"/><child link="head2"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.8" effort="5" velocity="1"/></joint>
  <joint name="camera_joint" type="fixed"><parent link="head2"/><child link="camera"/><origin xyz="0.1 0 0"/></joint>
  <joint name="wheel_joint" type="continuous"><parent link="base"/><child link="wheel"/><origin xyz="0 0.3 0.1" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
