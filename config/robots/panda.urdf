<?xml version="1.0"?>
<!--
  Franka Emika Panda (7 DoF), kinematics only: panda_link0 -> ... -> panda_link7 -> panda_link8 (flange, fixed).
  Written for rangedik from Franka Emika's published Craig (modified) DH parameters (metres, radians):
    i       1      2      3      4        5      6      7      flange
    a_i-1   0      0      0      0.0825  -0.0825 0      0.088  0
    d_i     0.333  0      0.316  0        0.384  0      0      0.107
    al_i-1  0     -pi/2   pi/2   pi/2    -pi/2   pi/2   pi/2   0
  Modified DH T_i = RotX(al_i-1) TransX(a_i-1) RotZ(q_i) TransZ(d_i) as a URDF origin of joint i in link i-1:
    xyz = (a_i-1, -sin(al_i-1) d_i, cos(al_i-1) d_i), rpy = (al_i-1, 0, 0), axis z.
  Limits (rad): +-2.8973, +-1.7628, +-2.8973, [-3.0718, -0.0698], +-2.8973, [-0.0175, 3.7525], +-2.8973.
  Velocity (rad/s): 2.175 (joints 1-4), 2.61 (joints 5-7). Efforts 87 (1-4) / 12 (5-7) N m.
  Check (pinocchio): q = (0, 0, 0, -1.5, 0, 1.5, 0) puts panda_link8 at (0.5477, 0, 0.6515) in panda_link0,
  pointing down (quaternion xyzw (1, 0, 0, 0)), manipulability 0.0851171.
  Collision geometry: the convex hulls (at most 150 vertices) of franka_ros's panda collision meshes (via example-robot-data 6.0.0), grafted by
  tools/graft_collision.py; sources and licences in meshes/README.md. rangedik itself uses the
  kinematic tree and the capsules of panda.toml, which `rangedik robot init` fitted to this geometry
  (tools/regenerate_robots.py). No inertials.
-->
<robot name="panda">
  <link name="panda_link0">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link0.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link1">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link1.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link2">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link2.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link3">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link3.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link4">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link4.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link5">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link5.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link6">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link6.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link7">
    <collision>
            <geometry>
                <mesh filename="meshes/panda/panda_link7.stl" />
            </geometry>
        </collision>
  </link>
  <link name="panda_link8"/>

  <!-- a0 = 0, d1 = 0.333, alpha0 = 0 -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <!-- a1 = 0, d2 = 0, alpha1 = -pi/2 -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>

  <!-- a2 = 0, d3 = 0.316, alpha2 = pi/2: xyz = (0, -0.316, 0) -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <!-- a3 = 0.0825, d4 = 0, alpha3 = pi/2 -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>

  <!-- a4 = -0.0825, d5 = 0.384, alpha4 = -pi/2: xyz = (-0.0825, 0.384, 0) -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <!-- a5 = 0, d6 = 0, alpha5 = pi/2 -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>

  <!-- a6 = 0.088, d7 = 0, alpha6 = pi/2 -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <!-- flange: d = 0.107 along z of link 7 -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
