<?xml version="1.0"?>
<!-- KUKA LWR4+ kinematics, written from the DH table of cpp/src/robot/kinematics.cpp (test data). -->
<robot name="lwr4p">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="link7"/>
  <link name="flange"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.9198621771937625" effort="100"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0.3105" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.9198621771937625" effort="100"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="2.234021442552742" effort="100"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0 0 0.4" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.234021442552742" effort="100"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="3.5604716740684323" effort="100"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0 0 0.39" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="3.2114058236695664" effort="100"/></joint>
  <joint name="joint7" type="revolute"><parent link="link6"/><child link="link7"/><origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="3.2114058236695664" effort="100"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="link7"/><child link="flange"/><origin xyz="0 0 0.078" rpy="0 0 0"/></joint>
</robot>
