<?xml version="1.0"?>
<!--
  Rethink Robotics Sawyer (7 DoF) right arm, kinematics only:
  base_link -> right_arm_base_link (fixed, identity) -> right_l0 ... right_l6 -> right_hand (fixed).
  Written for rangedik from Rethink Robotics' published joint-origin table (parent-link frame,
  xyz in m, rpy in rad); every joint axis is (0, 0, 1) of its child link:
    right_j0  xyz 0 0 0.08            rpy 0 0 0                   [-3.0503, 3.0503]  1.74 rad/s
    right_j1  xyz 0.081 0.05 0.237    rpy -pi/2 pi/2 0            [-3.8095, 2.2736]  1.328
    right_j2  xyz 0 -0.14 0.1425      rpy pi/2 0 0                [-3.0426, 3.0426]  1.957
    right_j3  xyz 0 -0.042 0.26       rpy -pi/2 0 0               [-3.0439, 3.0439]  1.957
    right_j4  xyz 0 -0.125 -0.1265    rpy pi/2 0 0                [-2.9761, 2.9761]  3.485
    right_j5  xyz 0 0.031 0.275       rpy -pi/2 0 0               [-2.9761, 2.9761]  3.485
    right_j6  xyz 0 -0.11 0.1053      rpy -pi/2 -0.17453 pi       [-4.7124, 4.7124]  4.545
    right_hand_joint (fixed) xyz 0 0 0.0245 rpy 0 0 pi/2
  Note the 10 deg (0.17453 rad) tilt in right_j6's origin.
  Efforts 80/80/40/40/9/9/9 N m (Sawyer joint torque ratings).
  Check (pinocchio): q = 0 puts right_hand at (1.0155, 0.1603, 0.3170) in base_link.
  Collision geometry: the convex hulls (at most 150 vertices) of sawyer_description's link meshes (via robosuite 1.5.2; its own collision shapes are a few spheres and cylinders that leave much of each link out), grafted by
  tools/graft_collision.py; sources and licences in meshes/README.md. rangedik itself uses the
  kinematic tree and the capsules of sawyer.toml, which `rangedik robot init` fitted to this geometry
  (tools/regenerate_robots.py). No inertials.
-->
<robot name="sawyer">
  <!-- The pedestal column under the arm mount (not in sawyer_description): 0.5 m tall, 0.16 m across. -->
  <link name="base_link">
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.08" length="0.5"/></geometry></collision>
  </link>
  <link name="right_arm_base_link">
    <collision><geometry><mesh filename="meshes/sawyer/right_arm_base_link.stl" /></geometry></collision>
  </link>
  <link name="right_l0">
    <collision><geometry><mesh filename="meshes/sawyer/right_l0.stl" /></geometry></collision>
  </link>
  <link name="right_l1">
    <collision><geometry><mesh filename="meshes/sawyer/right_l1.stl" /></geometry></collision>
  </link>
  <link name="right_l2">
    <collision><geometry><mesh filename="meshes/sawyer/right_l2.stl" /></geometry></collision>
  </link>
  <link name="right_l3">
    <collision><geometry><mesh filename="meshes/sawyer/right_l3.stl" /></geometry></collision>
  </link>
  <link name="right_l4">
    <collision><geometry><mesh filename="meshes/sawyer/right_l4.stl" /></geometry></collision>
  </link>
  <link name="right_l5">
    <collision><geometry><mesh filename="meshes/sawyer/right_l5.stl" /></geometry></collision>
  </link>
  <link name="right_l6">
    <collision><geometry><mesh filename="meshes/sawyer/right_l6.stl" /></geometry></collision>
  </link>
  <link name="right_hand"/>

  <joint name="right_arm_mount" type="fixed">
    <parent link="base_link"/>
    <child link="right_arm_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <joint name="right_j0" type="revolute">
    <parent link="right_arm_base_link"/>
    <child link="right_l0"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0503" upper="3.0503" effort="80" velocity="1.74"/>
  </joint>

  <joint name="right_j1" type="revolute">
    <parent link="right_l0"/>
    <child link="right_l1"/>
    <origin xyz="0.081 0.05 0.237" rpy="-1.5707963267948966 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.8095" upper="2.2736" effort="80" velocity="1.328"/>
  </joint>

  <joint name="right_j2" type="revolute">
    <parent link="right_l1"/>
    <child link="right_l2"/>
    <origin xyz="0 -0.14 0.1425" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0426" upper="3.0426" effort="40" velocity="1.957"/>
  </joint>

  <joint name="right_j3" type="revolute">
    <parent link="right_l2"/>
    <child link="right_l3"/>
    <origin xyz="0 -0.042 0.26" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0439" upper="3.0439" effort="40" velocity="1.957"/>
  </joint>

  <joint name="right_j4" type="revolute">
    <parent link="right_l3"/>
    <child link="right_l4"/>
    <origin xyz="0 -0.125 -0.1265" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9" velocity="3.485"/>
  </joint>

  <joint name="right_j5" type="revolute">
    <parent link="right_l4"/>
    <child link="right_l5"/>
    <origin xyz="0 0.031 0.275" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9" velocity="3.485"/>
  </joint>

  <!-- 10 deg tilt: pitch -0.17453 rad -->
  <joint name="right_j6" type="revolute">
    <parent link="right_l5"/>
    <child link="right_l6"/>
    <origin xyz="0 -0.11 0.1053" rpy="-1.5707963267948966 -0.17453 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="9" velocity="4.545"/>
  </joint>

  <joint name="right_hand_joint" type="fixed">
    <parent link="right_l6"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0.0245" rpy="0 0 1.5707963267948966"/>
  </joint>
</robot>
