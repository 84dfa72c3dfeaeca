<?xml version="1.0"?>
<!-- dexkin four-finger 16-joint hand: written for dexkin (BSD-3-Clause).  Its proportions follow the
     published dimensions of 16-joint research hands of the Allegro kind (phalanges of 5.4, 3.84 and
     2.67 cm, fingertip spheres of radius 1.2 cm) but it is not a copy of any vendor file.
     Palm frame: origin at the middle of the palm's top edge, z up along the fingers, x out of the
     palm's front face (the grasping side), y towards the index finger.  The palm is a box 2 cm
     thick, 11 cm wide and 9.5 cm tall behind the plane x = 0 and below z = 0.
     Index, middle and ring fingers stand on the top edge at y = 4.35, 0 and -4.35 cm: abduction about
     the palm x axis, then three flexion joints about y that curl the finger forwards (+x).
     The thumb is mounted on the palm front low on the index side; its base z axis points out of
     the palm (+x), its y axis along -y, and its flexion joints (about that y axis) curl it upwards
     (+z), opposing the fingers; its first joint, about its base x axis (the palm z axis), swings
     it across the palm.
     At q = 0 the fingers point straight up and the thumb straight forward.  Metres, radians. -->
<robot name="dexkin_four_finger_16dof">
  <link name="palm">
    <inertial>
      <origin xyz="-0.01 0 -0.0475"/>
      <mass value="0.4"/>
      <inertia ixx="0.000704" ixy="0" ixz="0" iyy="0.000314" iyz="0" izz="0.000417"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 -0.0475"/>
      <geometry><box size="0.02 0.11 0.095"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.01 0 -0.0475"/>
      <geometry><box size="0.02 0.11 0.095"/></geometry>
    </collision>
  </link>
  <!-- index finger -->
  <link name="index_base"/>
  <joint name="index_mount" type="fixed">
    <parent link="palm"/>
    <child link="index_base"/>
    <origin xyz="0 0.0435 0" rpy="0 0 0"/>
  </joint>
  <link name="index_link0">
    <inertial>
      <origin xyz="0 0 0.0082"/>
      <mass value="0.0119"/>
      <inertia ixx="5.52437667e-07" ixy="0" ixz="0" iyy="5.52437667e-07" iyz="0" izz="5.71438e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="index_joint0" type="revolute">
    <parent link="index_base"/>
    <child link="index_link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="index_link1">
    <inertial>
      <origin xyz="0 0 0.027"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <joint name="index_joint1" type="revolute">
    <parent link="index_link0"/>
    <child link="index_link1"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="index_link2">
    <inertial>
      <origin xyz="0 0 0.0192"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <joint name="index_joint2" type="revolute">
    <parent link="index_link1"/>
    <child link="index_link2"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="index_link3">
    <inertial>
      <origin xyz="0 0 0.01335"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <joint name="index_joint3" type="revolute">
    <parent link="index_link2"/>
    <child link="index_link3"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="index_tip">
    <inertial>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision name="index_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="index_tip_mount" type="fixed">
    <parent link="index_link3"/>
    <child link="index_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <!-- middle finger -->
  <link name="middle_base"/>
  <joint name="middle_mount" type="fixed">
    <parent link="palm"/>
    <child link="middle_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="middle_link0">
    <inertial>
      <origin xyz="0 0 0.0082"/>
      <mass value="0.0119"/>
      <inertia ixx="5.52437667e-07" ixy="0" ixz="0" iyy="5.52437667e-07" iyz="0" izz="5.71438e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="middle_joint0" type="revolute">
    <parent link="middle_base"/>
    <child link="middle_link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="middle_link1">
    <inertial>
      <origin xyz="0 0 0.027"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <joint name="middle_joint1" type="revolute">
    <parent link="middle_link0"/>
    <child link="middle_link1"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="middle_link2">
    <inertial>
      <origin xyz="0 0 0.0192"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <joint name="middle_joint2" type="revolute">
    <parent link="middle_link1"/>
    <child link="middle_link2"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="middle_link3">
    <inertial>
      <origin xyz="0 0 0.01335"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <joint name="middle_joint3" type="revolute">
    <parent link="middle_link2"/>
    <child link="middle_link3"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="middle_tip">
    <inertial>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision name="middle_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="middle_tip_mount" type="fixed">
    <parent link="middle_link3"/>
    <child link="middle_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <!-- ring finger -->
  <link name="ring_base"/>
  <joint name="ring_mount" type="fixed">
    <parent link="palm"/>
    <child link="ring_base"/>
    <origin xyz="0 -0.0435 0" rpy="0 0 0"/>
  </joint>
  <link name="ring_link0">
    <inertial>
      <origin xyz="0 0 0.0082"/>
      <mass value="0.0119"/>
      <inertia ixx="5.52437667e-07" ixy="0" ixz="0" iyy="5.52437667e-07" iyz="0" izz="5.71438e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><cylinder radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="ring_joint0" type="revolute">
    <parent link="ring_base"/>
    <child link="ring_link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="ring_link1">
    <inertial>
      <origin xyz="0 0 0.027"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <joint name="ring_joint1" type="revolute">
    <parent link="ring_link0"/>
    <child link="ring_link1"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="ring_link2">
    <inertial>
      <origin xyz="0 0 0.0192"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <joint name="ring_joint2" type="revolute">
    <parent link="ring_link1"/>
    <child link="ring_link2"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="ring_link3">
    <inertial>
      <origin xyz="0 0 0.01335"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <joint name="ring_joint3" type="revolute">
    <parent link="ring_link2"/>
    <child link="ring_link3"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="ring_tip">
    <inertial>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision name="ring_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="ring_tip_mount" type="fixed">
    <parent link="ring_link3"/>
    <child link="ring_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <!-- thumb: base z axis out of the palm (+x), flexion curls it up (+z) -->
  <link name="thumb_base"/>
  <joint name="thumb_mount" type="fixed">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0.0 0.02 -0.075" rpy="0 -1.5707963267948966 3.141592653589793"/>
  </joint>
  <link name="thumb_link0">
    <inertial>
      <origin xyz="0 0 0.00885"/>
      <mass value="0.0176"/>
      <inertia ixx="8.82068e-07" ixy="0" ixz="0" iyy="8.82068e-07" iyz="0" izz="8.45152e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.00885"/>
      <geometry><cylinder radius="0.0098" length="0.0177"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.00885"/>
      <geometry><cylinder radius="0.0098" length="0.0177"/></geometry>
    </collision>
  </link>
  <joint name="thumb_joint0" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-0.6" upper="0.9" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="thumb_link1">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.0119"/>
      <inertia ixx="2.764885667e-06" ixy="0" ixz="0" iyy="2.764885667e-06" iyz="0" izz="5.71438e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.0098" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.0098" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="thumb_joint1" type="revolute">
    <parent link="thumb_link0"/>
    <child link="thumb_link1"/>
    <origin xyz="0 0 0.0177" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.3" upper="1.6" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="thumb_link2">
    <inertial>
      <origin xyz="0 0 0.0257"/>
      <mass value="0.038"/>
      <inertia ixx="9.278586667e-06" ixy="0" ixz="0" iyy="9.278586667e-06" iyz="0" izz="1.82476e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0257"/>
      <geometry><cylinder radius="0.0098" length="0.0514"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0257"/>
      <geometry><cylinder radius="0.0098" length="0.0514"/></geometry>
    </collision>
  </link>
  <joint name="thumb_joint2" type="revolute">
    <parent link="thumb_link1"/>
    <child link="thumb_link2"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.19" upper="1.71" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="thumb_link3">
    <inertial>
      <origin xyz="0 0 0.02115"/>
      <mass value="0.0388"/>
      <inertia ixx="6.716959e-06" ixy="0" ixz="0" iyy="6.716959e-06" iyz="0" izz="1.863176e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02115"/>
      <geometry><cylinder radius="0.0098" length="0.0423"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02115"/>
      <geometry><cylinder radius="0.0098" length="0.0423"/></geometry>
    </collision>
  </link>
  <joint name="thumb_joint3" type="revolute">
    <parent link="thumb_link2"/>
    <child link="thumb_link3"/>
    <origin xyz="0 0 0.0514" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-0.23" upper="1.76" effort="0.7" velocity="6.0"/>
  </joint>
  <link name="thumb_tip">
    <inertial>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision name="thumb_tip_pad">
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="thumb_tip_mount" type="fixed">
    <parent link="thumb_link3"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 0.0423" rpy="0 0 0"/>
  </joint>
</robot>
