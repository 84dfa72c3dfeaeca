<!-- dexkin_allegro_like: a 16-joint four-finger hand of Allegro's layout, written for dexkin
     (BSD-3-Clause) in MJCF; not a copy of any vendor or model-collection file.  Its kinematics
     and collision geometry are those of dexkin's four_finger_16dof.urdf (same body names, joint
     names, axes, limits and dimensions; docs/hands.md §5 and §11): phalanges of 5.4, 3.84 and
     2.67 cm after a 1.64 cm abduction link, fingertip spheres of radius 1.2 cm (the published
     sources of these numbers are listed in docs/hands.md §11).
     Palm frame: origin at the middle of the palm's top edge, z up along the fingers, x out of the
     palm's front face (the grasping side), y towards the index finger; the palm is a box 2 cm
     thick, 11 cm wide and 9.5 cm tall behind x = 0 and below z = 0.  Index, middle and ring
     fingers: abduction about the palm x axis, then three flexion joints about y curling the
     finger towards +x.  The thumb is mounted on the palm front low on the index side, its base
     z axis out of the palm (+x), y along -y; its first joint (about the palm z axis) swings it
     across the palm, its flexion joints curl it upwards.  At q = 0 the fingers point straight up
     and the thumb straight forward.  Metres, radians.
     Load it by name: dexkin.fingers.shipped_hand_path("dexkin_allegro_like"). -->
<mujoco model="dexkin_allegro_like">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint type="hinge" damping="0.1" armature="0.001"/>
    <geom contype="1" conaffinity="1" condim="4" friction="1 0.01 0.0001" density="1100"/>
    <default class="abduction">
      <joint axis="1 0 0" range="-0.47 0.47"/>
    </default>
    <default class="flexion">
      <joint axis="0 1 0"/>
    </default>
    <default class="phalanx">
      <geom type="cylinder"/>
    </default>
    <default class="pad">
      <!-- the sphere's chart poles on the flexion axis (y), away from the pad -->
      <geom type="sphere" size="0.012" quat="0.7071067811865476 0.7071067811865476 0 0"/>
    </default>
  </default>
  <worldbody>
  <body name="palm">
    <geom name="palm" type="box" size="0.01 0.055 0.0475" pos="-0.01 0 -0.0475"/>
    <!-- index finger: mounted on the palm's top edge at y = 0.0435 -->
    <body name="index_base" pos="0 0.0435 0">
      <body name="index_link0">
        <joint name="index_joint0" class="abduction"/>
        <geom class="phalanx" size="0.0098 0.0082" pos="0 0 0.0082"/>
        <body name="index_link1" pos="0 0 0.0164">
          <joint name="index_joint1" class="flexion" range="-0.196 1.61"/>
          <geom class="phalanx" size="0.0098 0.027" pos="0 0 0.027"/>
          <body name="index_link2" pos="0 0 0.054">
            <joint name="index_joint2" class="flexion" range="-0.174 1.709"/>
            <geom class="phalanx" size="0.0098 0.0192" pos="0 0 0.0192"/>
            <body name="index_link3" pos="0 0 0.0384">
              <joint name="index_joint3" class="flexion" range="-0.227 1.618"/>
              <geom class="phalanx" size="0.0098 0.01335" pos="0 0 0.01335"/>
              <body name="index_tip" pos="0 0 0.0267">
                <geom name="index_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- middle finger: mounted on the palm's top edge at y = 0 -->
    <body name="middle_base" pos="0 0 0">
      <body name="middle_link0">
        <joint name="middle_joint0" class="abduction"/>
        <geom class="phalanx" size="0.0098 0.0082" pos="0 0 0.0082"/>
        <body name="middle_link1" pos="0 0 0.0164">
          <joint name="middle_joint1" class="flexion" range="-0.196 1.61"/>
          <geom class="phalanx" size="0.0098 0.027" pos="0 0 0.027"/>
          <body name="middle_link2" pos="0 0 0.054">
            <joint name="middle_joint2" class="flexion" range="-0.174 1.709"/>
            <geom class="phalanx" size="0.0098 0.0192" pos="0 0 0.0192"/>
            <body name="middle_link3" pos="0 0 0.0384">
              <joint name="middle_joint3" class="flexion" range="-0.227 1.618"/>
              <geom class="phalanx" size="0.0098 0.01335" pos="0 0 0.01335"/>
              <body name="middle_tip" pos="0 0 0.0267">
                <geom name="middle_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- ring finger: mounted on the palm's top edge at y = -0.0435 -->
    <body name="ring_base" pos="0 -0.0435 0">
      <body name="ring_link0">
        <joint name="ring_joint0" class="abduction"/>
        <geom class="phalanx" size="0.0098 0.0082" pos="0 0 0.0082"/>
        <body name="ring_link1" pos="0 0 0.0164">
          <joint name="ring_joint1" class="flexion" range="-0.196 1.61"/>
          <geom class="phalanx" size="0.0098 0.027" pos="0 0 0.027"/>
          <body name="ring_link2" pos="0 0 0.054">
            <joint name="ring_joint2" class="flexion" range="-0.174 1.709"/>
            <geom class="phalanx" size="0.0098 0.0192" pos="0 0 0.0192"/>
            <body name="ring_link3" pos="0 0 0.0384">
              <joint name="ring_joint3" class="flexion" range="-0.227 1.618"/>
              <geom class="phalanx" size="0.0098 0.01335" pos="0 0 0.01335"/>
              <body name="ring_tip" pos="0 0 0.0267">
                <geom name="ring_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- thumb: base at (0, 2, -7.5) cm, its z axis out of the palm (+x), its y axis along -y -->
    <body name="thumb_base" pos="0 0.02 -0.075" xyaxes="0 0 1 0 -1 0">
      <body name="thumb_link0">
        <joint name="thumb_joint0" axis="1 0 0" range="-0.6 0.9"/>
        <geom class="phalanx" size="0.0098 0.00885" pos="0 0 0.00885"/>
        <body name="thumb_link1" pos="0 0 0.0177">
          <joint name="thumb_joint1" class="flexion" range="-0.3 1.6"/>
          <geom class="phalanx" size="0.0098 0.025" pos="0 0 0.025"/>
          <body name="thumb_link2" pos="0 0 0.05">
            <joint name="thumb_joint2" class="flexion" range="-0.19 1.71"/>
            <geom class="phalanx" size="0.0098 0.0257" pos="0 0 0.0257"/>
            <body name="thumb_link3" pos="0 0 0.0514">
              <joint name="thumb_joint3" class="flexion" range="-0.23 1.76"/>
              <geom class="phalanx" size="0.0098 0.02115" pos="0 0 0.02115"/>
              <body name="thumb_tip" pos="0 0 0.0423">
                <geom name="thumb_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
  </worldbody>
  <contact>
    <!-- the abduction links stand on the palm's edges (their bodies are the palm's grandchildren,
         which MuJoCo's parent filter does not cover) -->
    <exclude body1="palm" body2="index_link0"/>
    <exclude body1="palm" body2="middle_link0"/>
    <exclude body1="palm" body2="ring_link0"/>
    <exclude body1="palm" body2="thumb_link0"/>
  </contact>
</mujoco>
