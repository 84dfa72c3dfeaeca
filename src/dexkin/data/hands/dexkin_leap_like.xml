<!-- dexkin_leap_like: a 16-joint four-finger hand of LEAP Hand's layout, written for dexkin
     (BSD-3-Clause) in MJCF; not a copy of any vendor or model-collection file.  The layout is
     LEAP's (Shaw, Agarwal, Pathak, RSS 2023): three fingers and a thumb, four joints each, the
     fingers with LEAP's "universal" MCP joint, whose side-to-side (abduction) axis comes after the
     MCP flexion joint and turns with it, so that the finger can move sideways in every flexed
     pose.  Every length, radius and limit is chosen (docs/hands.md section 11 lists them).
     Palm frame: origin at the middle of the palm's top edge, z up along the fingers, x out of the
     palm's front face (the grasping side), y towards the index finger; the palm is a box 2.4 cm
     thick, 13.2 cm wide and 10 cm tall behind x = 0 and below z = 0.  Index, middle and ring:
     MCP flexion about y (curling the finger towards +x), then abduction about the flexed finger's
     own x axis, then PIP and DIP flexion about y.  The thumb is mounted on the palm front low on
     the index side, its base z axis out of the palm (+x), y along -y; its first joint (about the
     palm z axis) swings it across the palm, its three flexion joints curl it upwards.  At q = 0
     the fingers point straight up and the thumb straight forward.  Metres, radians.
     Load it by name: "dexkin:dexkin_leap_like". -->
<mujoco model="dexkin_leap_like">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint type="hinge" damping="0.1" armature="0.001"/>
    <geom contype="1" conaffinity="1" condim="4" friction="1 0.01 0.0001" density="1100"/>
    <default class="abduction">
      <joint axis="1 0 0" range="-1.04 1.04"/>
    </default>
    <default class="flexion">
      <joint axis="0 1 0"/>
    </default>
    <default class="phalanx">
      <geom type="cylinder"/>
    </default>
    <default class="pad">
      <!-- the sphere's chart poles on the flexion axis (y), away from the pad -->
      <geom type="sphere" size="0.013" quat="0.7071067811865476 0.7071067811865476 0 0"/>
    </default>
  </default>
  <worldbody>
  <body name="palm">
    <geom name="palm" type="box" size="0.012 0.066 0.05" pos="-0.012 0 -0.05"/>
    <!-- index finger: MCP on the palm's top edge at y = 0.045 -->
    <body name="index_base" pos="0 0.045 0">
      <body name="index_link0">
        <joint name="index_mcp_flex" class="flexion" range="-0.31 2.23"/>
        <geom class="phalanx" size="0.011 0.006" pos="0 0 0.006"/>
        <body name="index_link1" pos="0 0 0.012">
          <joint name="index_mcp_abd" class="abduction"/>
          <geom class="phalanx" size="0.011 0.025" pos="0 0 0.025"/>
          <body name="index_link2" pos="0 0 0.050">
            <joint name="index_pip" class="flexion" range="-0.51 1.88"/>
            <geom class="phalanx" size="0.011 0.019" pos="0 0 0.019"/>
            <body name="index_link3" pos="0 0 0.038">
              <joint name="index_dip" class="flexion" range="-0.37 2.04"/>
              <geom class="phalanx" size="0.011 0.012" pos="0 0 0.012"/>
              <body name="index_tip" pos="0 0 0.036">
                <geom name="index_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- middle finger: MCP on the palm's top edge at y = 0 -->
    <body name="middle_base" pos="0 0 0">
      <body name="middle_link0">
        <joint name="middle_mcp_flex" class="flexion" range="-0.31 2.23"/>
        <geom class="phalanx" size="0.011 0.006" pos="0 0 0.006"/>
        <body name="middle_link1" pos="0 0 0.012">
          <joint name="middle_mcp_abd" class="abduction"/>
          <geom class="phalanx" size="0.011 0.025" pos="0 0 0.025"/>
          <body name="middle_link2" pos="0 0 0.050">
            <joint name="middle_pip" class="flexion" range="-0.51 1.88"/>
            <geom class="phalanx" size="0.011 0.019" pos="0 0 0.019"/>
            <body name="middle_link3" pos="0 0 0.038">
              <joint name="middle_dip" class="flexion" range="-0.37 2.04"/>
              <geom class="phalanx" size="0.011 0.012" pos="0 0 0.012"/>
              <body name="middle_tip" pos="0 0 0.036">
                <geom name="middle_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- ring finger: MCP on the palm's top edge at y = -0.045 -->
    <body name="ring_base" pos="0 -0.045 0">
      <body name="ring_link0">
        <joint name="ring_mcp_flex" class="flexion" range="-0.31 2.23"/>
        <geom class="phalanx" size="0.011 0.006" pos="0 0 0.006"/>
        <body name="ring_link1" pos="0 0 0.012">
          <joint name="ring_mcp_abd" class="abduction"/>
          <geom class="phalanx" size="0.011 0.025" pos="0 0 0.025"/>
          <body name="ring_link2" pos="0 0 0.050">
            <joint name="ring_pip" class="flexion" range="-0.51 1.88"/>
            <geom class="phalanx" size="0.011 0.019" pos="0 0 0.019"/>
            <body name="ring_link3" pos="0 0 0.038">
              <joint name="ring_dip" class="flexion" range="-0.37 2.04"/>
              <geom class="phalanx" size="0.011 0.012" pos="0 0 0.012"/>
              <body name="ring_tip" pos="0 0 0.036">
                <geom name="ring_pad" class="pad"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- thumb: base at (0, 2.5, -8) cm, its z axis out of the palm (+x), its y axis along -y -->
    <body name="thumb_base" pos="0 0.025 -0.08" xyaxes="0 0 1 0 -1 0">
      <body name="thumb_link0">
        <joint name="thumb_swing" axis="1 0 0" range="-0.35 2.09"/>
        <geom class="phalanx" size="0.011 0.008" pos="0 0 0.008"/>
        <body name="thumb_link1" pos="0 0 0.016">
          <joint name="thumb_mcp" class="flexion" range="-0.47 2.44"/>
          <geom class="phalanx" size="0.011 0.024" pos="0 0 0.024"/>
          <body name="thumb_link2" pos="0 0 0.048">
            <joint name="thumb_pip" class="flexion" range="-1.2 1.9"/>
            <geom class="phalanx" size="0.011 0.023" pos="0 0 0.023"/>
            <body name="thumb_link3" pos="0 0 0.046">
              <joint name="thumb_dip" class="flexion" range="-1.34 1.88"/>
              <geom class="phalanx" size="0.011 0.018" pos="0 0 0.018"/>
              <body name="thumb_tip" pos="0 0 0.044">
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
    <!-- the first links stand on the palm's edges (the palm's grandchildren, which MuJoCo's
         parent filter does not cover) -->
    <exclude body1="palm" body2="index_link0"/>
    <exclude body1="palm" body2="middle_link0"/>
    <exclude body1="palm" body2="ring_link0"/>
    <exclude body1="palm" body2="thumb_link0"/>
  </contact>
</mujoco>
