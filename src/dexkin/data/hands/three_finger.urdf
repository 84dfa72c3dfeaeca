<?xml version="1.0"?>
<!-- dexkin three-finger hand: written for dexkin (BSD-3-Clause), not derived from any vendor model.
     A round palm (radius 8.5 cm) with three identical fingers 120 degrees apart, their bases 7 cm from
     the palm axis.  Each finger: abduction (about the base x axis, which points at the palm axis),
     then two flexion joints (about the base y axis) that curl the finger towards the palm axis.
     Knuckle 1 cm above the palm, flexion axes at 2.5 cm; proximal phalanx 5 cm, distal 4 cm to the
     centre of a spherical fingertip of radius 1 cm.  At q = 0 the fingers point straight up (+z).
     Lengths in metres, angles in radians. -->
<robot name="dexkin_three_finger">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.01"/>
      <mass value="0.4"/>
      <inertia ixx="0.000736" ixy="0" ixz="0" iyy="0.000736" iyz="0" izz="0.001445"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01"/>
      <geometry><cylinder radius="0.085" length="0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01"/>
      <geometry><cylinder radius="0.085" length="0.02"/></geometry>
    </collision>
  </link>
  <!-- finger f1: base at azimuth 0 deg -->
  <link name="f1_base"/>
  <joint name="f1_mount" type="fixed">
    <parent link="palm"/>
    <child link="f1_base"/>
    <origin xyz="0.07 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="f1_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.02"/>
      <inertia ixx="8.75e-07" ixy="0" ixz="0" iyy="8.75e-07" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="f1_abduction" type="revolute">
    <parent link="f1_base"/>
    <child link="f1_knuckle"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f1_proximal">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.143333333e-06" ixy="0" ixz="0" iyy="9.143333333e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="f1_proximal_flex" type="revolute">
    <parent link="f1_knuckle"/>
    <child link="f1_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.5" upper="1.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f1_distal">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.03"/>
      <inertia ixx="4.48e-06" ixy="0" ixz="0" iyy="4.48e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="f1_distal_flex" type="revolute">
    <parent link="f1_proximal"/>
    <child link="f1_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.3" upper="1.8" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f1_tip">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
    </visual>
    <collision name="f1_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="f1_tip_mount" type="fixed">
    <parent link="f1_distal"/>
    <child link="f1_tip"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
  </joint>
  <!-- finger f2: base at azimuth 120 deg -->
  <link name="f2_base"/>
  <joint name="f2_mount" type="fixed">
    <parent link="palm"/>
    <child link="f2_base"/>
    <origin xyz="-0.035 0.060621778264911 0" rpy="0 0 -1.047197551196598"/>
  </joint>
  <link name="f2_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.02"/>
      <inertia ixx="8.75e-07" ixy="0" ixz="0" iyy="8.75e-07" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="f2_abduction" type="revolute">
    <parent link="f2_base"/>
    <child link="f2_knuckle"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f2_proximal">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.143333333e-06" ixy="0" ixz="0" iyy="9.143333333e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="f2_proximal_flex" type="revolute">
    <parent link="f2_knuckle"/>
    <child link="f2_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.5" upper="1.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f2_distal">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.03"/>
      <inertia ixx="4.48e-06" ixy="0" ixz="0" iyy="4.48e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="f2_distal_flex" type="revolute">
    <parent link="f2_proximal"/>
    <child link="f2_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.3" upper="1.8" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f2_tip">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
    </visual>
    <collision name="f2_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="f2_tip_mount" type="fixed">
    <parent link="f2_distal"/>
    <child link="f2_tip"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
  </joint>
  <!-- finger f3: base at azimuth 240 deg -->
  <link name="f3_base"/>
  <joint name="f3_mount" type="fixed">
    <parent link="palm"/>
    <child link="f3_base"/>
    <origin xyz="-0.035 -0.060621778264911 0" rpy="0 0 1.047197551196597"/>
  </joint>
  <link name="f3_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.02"/>
      <inertia ixx="8.75e-07" ixy="0" ixz="0" iyy="8.75e-07" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075"/>
      <geometry><cylinder radius="0.01" length="0.015"/></geometry>
    </collision>
  </link>
  <joint name="f3_abduction" type="revolute">
    <parent link="f3_base"/>
    <child link="f3_knuckle"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f3_proximal">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.143333333e-06" ixy="0" ixz="0" iyy="9.143333333e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="f3_proximal_flex" type="revolute">
    <parent link="f3_knuckle"/>
    <child link="f3_proximal"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.5" upper="1.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f3_distal">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.03"/>
      <inertia ixx="4.48e-06" ixy="0" ixz="0" iyy="4.48e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="f3_distal_flex" type="revolute">
    <parent link="f3_proximal"/>
    <child link="f3_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.3" upper="1.8" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="f3_tip">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
    </visual>
    <collision name="f3_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="f3_tip_mount" type="fixed">
    <parent link="f3_distal"/>
    <child link="f3_tip"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
  </joint>
</robot>
