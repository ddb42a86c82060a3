<?xml version="1.0"?>
<!--
  Universal Robots UR5 (6 DoF), kinematics only: base_link -> ... -> tool0.
  Written for rangedik from the manufacturer's published standard DH parameters (metres, radians):
    d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823,
    alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), a1 = a4 = a5 = a6 = 0.
  Expressed as the usual URDF joint-origin chain, base_link -> tool0 = Rz(pi) * T_DH(q):
    shoulder_pan  z 0.089159                 (axis z)
    shoulder_lift y 0.13585, pitch +pi/2     (axis y)
    elbow         (0, -0.1197, 0.425)        (axis y)
    wrist_1       z 0.39225, pitch +pi/2     (axis y)
    wrist_2       y 0.093                    (axis z)
    wrist_3       z 0.09465                  (axis y)
    tool0         y 0.0823, roll -pi/2       (fixed)
  0.13585 - 0.1197 + 0.093 = 0.10915 = d4.
  Limits: +-2pi (elbow +-pi), velocity pi rad/s; efforts 150/150/150/28/28/28 N m (UR5 data sheet).
  Check (pinocchio): q = (0, -pi/2, pi/2, -pi/2, -pi/2, 0) puts tool0 at (0.4869, 0.10915, 0.431859),
  Yoshikawa manipulability 0.0811693.
  Collision geometry: the convex hulls (at most 150 vertices) of ros-industrial universal_robot's ur5 collision meshes (via example-robot-data 6.0.0), grafted by
  tools/graft_collision.py; sources and licences in meshes/README.md. rangedik itself uses the
  kinematic tree and the capsules of ur5.toml, which `rangedik robot init` fitted to this geometry
  (tools/regenerate_robots.py). No inertials.
-->
<robot name="ur5">
  <link name="base_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/base_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/shoulder_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/upper_arm_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/forearm_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/wrist_1_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/wrist_2_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <geometry>
        <mesh filename="meshes/ur5/wrist_3_link.stl" />
      </geometry>
    </collision>
  </link>
  <link name="tool0"/>

  <!-- d1 = 0.089159 -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- shoulder offset 0.13585 along y, 90 deg pitch (alpha1 = pi/2) -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- |a2| = 0.425 along the upper arm, elbow offset -0.1197 along y -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>

  <!-- |a3| = 0.39225 along the forearm, 90 deg pitch -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- remainder of d4: 0.10915 - 0.13585 + 0.1197 = 0.093 -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- d5 = 0.09465 -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>

  <!-- d6 = 0.0823, tool flange frame (z out of the flange): roll -pi/2 -->
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
</robot>
