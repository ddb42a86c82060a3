<?xml version="1.0" encoding="utf-8"?>
<!-- =================================================================================== -->
<!-- |    Banner imitating xacro output. There is no .xacro source: edit this file.       | -->
<!-- =================================================================================== -->
<!--
  rangedik test robot: written for rangedik to look like a URDF downloaded from a vendor's
  *_description package (package:// meshes that do not exist here, inertials, transmissions,
  gazebo tags, materials). Kinematics are invented; pinocchio fixtures in tests/fixtures/.
  Tree: world -(fixed, offset+yaw)-> base_link -(prismatic lift_joint)-> lift_link
        -(continuous torso_joint)-> torso_link, which branches into
        left:  left_shoulder_joint, left_elbow_joint, [fixed left_wrist_mount, rpy], left_wrist_joint -> left_tool
        right: right_shoulder_joint, right_elbow_joint, [fixed right_forearm_mount, rpy],
               right_wrist_pitch_joint, right_wrist_roll_joint -> right_tool
        plus a dangling fixed head_camera_link.
  Both chains base_link->left_tool and base_link->right_tool share lift_joint and torso_joint.
  Deliberate quirks: un-normalised axes ("1 1 0", "0 0.6 0.8", "0.3 -0.4 1.2", "1 0 1"; the URDF
  spec and pinocchio normalise them), a revolute joint without <axis> (default 1 0 0), a joint
  without <origin> (identity), a world root link, fixed joints with non-zero rpy mid-chain.
-->
<robot name="third_party_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <material name="dark_grey"><color rgba="0.2 0.2 0.2 1.0"/></material>
  <material name="silver"><color rgba="0.75 0.75 0.75 1.0"/></material>
  <material name="orange"><color rgba="1.0 0.423529411765 0.0392156862745 1.0"/></material>
  <material name="black"><color rgba="0 0 0 1"/></material>

  <link name="world"/>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/base_link.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://third_party_arm_description/meshes/collision/base_link.stl"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="8.2"/>
      <inertia ixx="0.061" ixy="0.0" ixz="0.0" iyy="0.061" iyz="0.0" izz="0.048"/>
    </inertial>
  </link>
  <link name="lift_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/lift_link.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.16 0.16 0.30"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="3.1"/>
      <inertia ixx="0.029" ixy="0.0" ixz="0.0" iyy="0.029" iyz="0.0" izz="0.011"/>
    </inertial>
  </link>
  <link name="torso_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/torso_link.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://third_party_arm_description/meshes/collision/torso_link.stl"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.01 0 0.14" rpy="0 0 0"/>
      <mass value="5.4"/>
      <inertia ixx="0.052" ixy="0.0" ixz="0.0" iyy="0.044" iyz="0.0" izz="0.031"/>
    </inertial>
  </link>
  <link name="head_camera_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/camera.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.12 0.03"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="0.00028" ixy="0.0" ixz="0.0" iyy="4e-05" iyz="0.0" izz="0.00028"/>
    </inertial>
  </link>
  <link name="left_upper_arm">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/upper_arm.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.30"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.9"/>
      <inertia ixx="0.0021" ixy="0.0" ixz="0.0" iyy="0.0158" iyz="0.0" izz="0.0158"/>
    </inertial>
  </link>
  <link name="left_forearm">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/forearm.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.25"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0011" ixy="0.0" ixz="0.0" iyy="0.0072" iyz="0.0" izz="0.0072"/>
    </inertial>
  </link>
  <link name="left_wrist_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/wrist_base.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.00022" ixy="0.0" ixz="0.0" iyy="0.00022" iyz="0.0" izz="0.00022"/>
    </inertial>
  </link>
  <link name="left_wrist_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/wrist.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://third_party_arm_description/meshes/collision/wrist.stl"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.00031" ixy="0.0" ixz="0.0" iyy="0.00045" iyz="0.0" izz="0.00045"/>
    </inertial>
  </link>
  <link name="left_tool"/>
  <link name="right_upper_arm">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/upper_arm.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.30"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.9"/>
      <inertia ixx="0.0021" ixy="0.0" ixz="0.0" iyy="0.0158" iyz="0.0" izz="0.0158"/>
    </inertial>
  </link>
  <link name="right_forearm">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/forearm.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.25"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0011" ixy="0.0" ixz="0.0" iyy="0.0072" iyz="0.0" izz="0.0072"/>
    </inertial>
  </link>
  <link name="right_wrist_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/wrist_base.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.00022" ixy="0.0" ixz="0.0" iyy="0.00022" iyz="0.0" izz="0.00022"/>
    </inertial>
  </link>
  <link name="right_wrist_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/wrist.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://third_party_arm_description/meshes/collision/wrist.stl"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.00031" ixy="0.0" ixz="0.0" iyy="0.00045" iyz="0.0" izz="0.00045"/>
    </inertial>
  </link>
  <link name="right_hand_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://third_party_arm_description/meshes/visual/hand.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://third_party_arm_description/meshes/collision/hand.stl"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00052" ixy="0.0" ixz="0.0" iyy="0.00061" iyz="0.0" izz="0.00061"/>
    </inertial>
  </link>
  <link name="right_tool"/>

  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.25 -0.15 0.1" rpy="0 0 0.4"/>
  </joint>

  <joint name="lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="lift_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="500" velocity="0.1"/>
    <dynamics damping="10.0" friction="5.0"/>
    <safety_controller soft_lower_limit="0.005" soft_upper_limit="0.495" k_position="100" k_velocity="2000"/>
  </joint>

  <joint name="torso_joint" type="continuous">
    <parent link="lift_link"/>
    <child link="torso_link"/>
    <origin xyz="0.05 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="120" velocity="1.0"/>
    <dynamics damping="1.0"/>
  </joint>

  <joint name="head_camera_mount" type="fixed">
    <parent link="torso_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.08 0 0.32" rpy="0 0.4 0"/>
  </joint>

  <!-- left arm -->
  <joint name="left_shoulder_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0.2 0.15" rpy="0.2 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>

  <joint name="left_elbow_joint" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40" velocity="2.5"/>
  </joint>

  <joint name="left_wrist_mount" type="fixed">
    <parent link="left_forearm"/>
    <child link="left_wrist_base"/>
    <origin xyz="0.25 0 0.02" rpy="0.1 -0.35 0.5"/>
  </joint>

  <joint name="left_wrist_joint" type="revolute">
    <parent link="left_wrist_base"/>
    <child link="left_wrist_link"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0.3 -0.4 1.2"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="3.0"/>
  </joint>

  <joint name="left_tool_joint" type="fixed">
    <parent link="left_wrist_link"/>
    <child link="left_tool"/>
    <origin xyz="0.08 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <!-- right arm -->
  <joint name="right_shoulder_joint" type="revolute">
    <parent link="torso_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 -0.2 0.15" rpy="-0.2 0 0"/>
    <axis xyz="0 -0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2.0"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>

  <joint name="right_elbow_joint" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="0.3" effort="40" velocity="2.5"/>
  </joint>

  <joint name="right_forearm_mount" type="fixed">
    <parent link="right_forearm"/>
    <child link="right_wrist_base"/>
    <origin xyz="0.12 0 0" rpy="0 0 -0.6"/>
  </joint>

  <!-- no <origin>: identity placement -->
  <joint name="right_wrist_pitch_joint" type="revolute">
    <parent link="right_wrist_base"/>
    <child link="right_wrist_link"/>
    <axis xyz="1 0 1"/>
    <limit lower="-1.9" upper="1.9" effort="10" velocity="3.0"/>
  </joint>

  <!-- no <axis>: the URDF default (1 0 0) -->
  <joint name="right_wrist_roll_joint" type="revolute">
    <parent link="right_wrist_link"/>
    <child link="right_hand_link"/>
    <origin xyz="0.13 0 0" rpy="0 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="3.0"/>
  </joint>

  <joint name="right_tool_joint" type="fixed">
    <parent link="right_hand_link"/>
    <child link="right_tool"/>
    <origin xyz="0.07 0.01 0" rpy="0 0 0.25"/>
  </joint>

  <transmission name="lift_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="lift_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="lift_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="torso_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="torso_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="torso_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="left_shoulder_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_shoulder_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="left_shoulder_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="left_elbow_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_elbow_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="left_elbow_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="left_wrist_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_wrist_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="left_wrist_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_shoulder_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_shoulder_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_shoulder_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_elbow_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_elbow_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_elbow_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_wrist_pitch_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_wrist_pitch_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_wrist_pitch_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_wrist_roll_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_wrist_roll_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_wrist_roll_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>

  <gazebo>
    <plugin name="gazebo_ros_control" filename="libgazebo_ros_control.so">
      <robotNamespace>/third_party_arm</robotNamespace>
      <robotSimType>gazebo_ros_control/DefaultRobotHWSim</robotSimType>
    </plugin>
  </gazebo>
  <gazebo reference="base_link">
    <material>Gazebo/DarkGrey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="lift_link">
    <material>Gazebo/Grey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="torso_link">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="head_camera_link">
    <material>Gazebo/Black</material>
    <sensor type="camera" name="head_camera">
      <update_rate>30.0</update_rate>
      <camera name="head"><horizontal_fov>1.047</horizontal_fov>
        <image><width>640</width><height>480</height><format>R8G8B8</format></image>
        <clip><near>0.05</near><far>8.0</far></clip></camera>
      <plugin name="camera_controller" filename="libgazebo_ros_camera.so"><frameName>head_camera_link</frameName></plugin>
    </sensor>
  </gazebo>
  <gazebo reference="left_upper_arm">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="left_forearm">
    <material>Gazebo/Grey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="left_wrist_base">
    <material>Gazebo/DarkGrey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="left_wrist_link">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_upper_arm">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_forearm">
    <material>Gazebo/Grey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_wrist_base">
    <material>Gazebo/DarkGrey</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_wrist_link">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_hand_link">
    <material>Gazebo/Black</material>
    <selfCollide>false</selfCollide>
  </gazebo>
</robot>
