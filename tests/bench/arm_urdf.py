"""A small synthetic URDF (4 revolute joints about x, y, a tilted axis and z,
plus a prismatic finger) for the URDF loader tests."""

URDF = """<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="2.0"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.05 0 0.15"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0.002" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0 0.02 0.1"/><mass value="1.0"/>
    <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.006" iyz="0.001" izz="0.004"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
  <link name="tool"/>
  <link name="finger"><inertial><mass value="0.05"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="1.5"/>
    <dynamics damping="0.2" friction="0.1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="0.3 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.8" effort="50" velocity="1.5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.1 0 0.3" rpy="0 0.4 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="2"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0.05 0.25" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l4"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/></joint>
  <joint name="finger_joint" type="prismatic"><parent link="l4"/><child link="finger"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.2"/></joint>
</robot>
"""
