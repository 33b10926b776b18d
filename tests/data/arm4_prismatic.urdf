<?xml version="1.0"?>
<!-- A small free-floating test arm: joints 1, 2 and 4 revolute, joint 3 prismatic (a telescoping
     link along x).  Masses and inertias are round numbers: every link has an inertia about
     every axis, so that no joint's subtree is massless. -->
<robot name="arm4_prismatic">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="100"/><inertia ixx="100" ixy="0" ixz="0" iyy="100" iyz="0" izz="100"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.25"/><mass value="10"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.05"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.5 0 0"/><mass value="8"/><inertia ixx="0.04" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="0.7"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.3 0 0"/><mass value="5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>
  </link>
  <link name="link4">
    <inertial><origin xyz="0 0.3 0"/><mass value="10"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.08"/></inertial>
  </link>
  <link name="ee"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" velocity="1e30" effort="1e30"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="1e30" effort="1e30"/>
  </joint>
  <joint name="joint3" type="prismatic">
    <parent link="link2"/><child link="link3"/><origin xyz="1.0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" velocity="1e30" effort="1e30"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/><origin xyz="0.6 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" velocity="1e30" effort="1e30"/>
  </joint>
  <joint name="ee_fixed" type="fixed">
    <parent link="link4"/><child link="ee"/><origin xyz="0.2 0 0"/>
  </joint>
</robot>
