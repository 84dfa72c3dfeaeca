<!-- dexkin_shadow_like: a five-finger hand of the Shadow Dexterous Hand's layout with coupled
     distal joints, written for dexkin (BSD-3-Clause) in MJCF; not a copy of any vendor or
     model-collection file.  Layout (Shadow's published kinematic structure): four fingers FF, MF,
     RF, LF with a universal knuckle (abduction j4, flexion j3) and two one-axis joints (j2, j1),
     the distal joint j1 coupled to j2 (j1 = j2, an <equality joint>); the little finger on a
     metacarpal with a palm-curl joint lfj5; a five-joint thumb (thj5 swing, thj4 flexion, thj3 a
     second swing, thj2 and thj1 flexion).  22 joints, 18 independent.  The overall finger length
     (100 mm knuckle to tip), thumb length (102 mm), palm length (99 mm), width (84 mm) and
     thickness (22 mm) are Shadow's published numbers; how they are split and everything else is
     chosen (docs/hands.md section 11).
     Palm frame: origin at the middle of the palm's top edge (the knuckle line), z up along the
     fingers, x out of the palm's front face (the grasping side), y towards the first finger FF;
     the palm is a box 2.2 cm thick, 8.4 cm wide and 9.9 cm tall behind x = 0 and below z = 0.
     Fingers: abduction j4 about x, flexion j3, j2, j1 about y (curling towards +x).  The thumb is
     mounted on the palm front low on FF's side, its base z axis out of the palm (+x), y along -y:
     thj5 and thj3 (about the palm z axis at q = 0) swing it across the palm, thj4, thj2 and thj1
     (about its y axis) curl it.  At q = 0 the fingers point straight up and the thumb straight
     forward.  Metres, radians.  Load it by name: "dexkin:dexkin_shadow_like". -->
<mujoco model="dexkin_shadow_like">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint type="hinge" damping="0.1" armature="0.001"/>
    <geom contype="1" conaffinity="1" condim="4" friction="1 0.01 0.0001" density="1100"/>
    <default class="abduction">
      <joint axis="1 0 0" range="-0.349 0.349"/>
    </default>
    <default class="flexion">
      <joint axis="0 1 0"/>
    </default>
    <default class="phalanx">
      <geom type="cylinder"/>
    </default>
    <default class="hub">
      <!-- the knuckles' and the thumb base's mass; no collisions -->
      <geom type="sphere" size="0.008" contype="0" conaffinity="0"/>
    </default>
    <default class="pad">
      <!-- the sphere's chart poles on the flexion axis (y), away from the pad -->
      <geom type="sphere" size="0.01" quat="0.7071067811865476 0.7071067811865476 0 0"/>
    </default>
  </default>
  <worldbody>
  <body name="palm">
    <geom name="palm" type="box" size="0.011 0.042 0.0495" pos="-0.011 0 -0.0495"/>
    <!-- FF: knuckle on the palm's top edge at y = 0.0315 -->
    <body name="ffknuckle" pos="0 0.0315 0">
      <joint name="ffj4" class="abduction"/>
      <geom class="hub"/>
      <body name="ffproximal">
        <joint name="ffj3" class="flexion" range="-0.262 1.571"/>
        <geom class="phalanx" size="0.01 0.0225" pos="0 0 0.0225"/>
        <body name="ffmiddle" pos="0 0 0.045">
          <joint name="ffj2" class="flexion" range="0 1.571"/>
          <geom class="phalanx" size="0.0095 0.0125" pos="0 0 0.0125"/>
          <body name="ffdistal" pos="0 0 0.025">
            <joint name="ffj1" class="flexion" range="0 1.571"/>
            <geom class="phalanx" size="0.009 0.01" pos="0 0 0.01"/>
            <body name="fftip" pos="0 0 0.02">
              <geom name="ff_pad" class="pad"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- MF: knuckle on the palm's top edge at y = 0.0105 -->
    <body name="mfknuckle" pos="0 0.0105 0">
      <joint name="mfj4" class="abduction"/>
      <geom class="hub"/>
      <body name="mfproximal">
        <joint name="mfj3" class="flexion" range="-0.262 1.571"/>
        <geom class="phalanx" size="0.01 0.0225" pos="0 0 0.0225"/>
        <body name="mfmiddle" pos="0 0 0.045">
          <joint name="mfj2" class="flexion" range="0 1.571"/>
          <geom class="phalanx" size="0.0095 0.0125" pos="0 0 0.0125"/>
          <body name="mfdistal" pos="0 0 0.025">
            <joint name="mfj1" class="flexion" range="0 1.571"/>
            <geom class="phalanx" size="0.009 0.01" pos="0 0 0.01"/>
            <body name="mftip" pos="0 0 0.02">
              <geom name="mf_pad" class="pad"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- RF: knuckle on the palm's top edge at y = -0.0105 -->
    <body name="rfknuckle" pos="0 -0.0105 0">
      <joint name="rfj4" class="abduction"/>
      <geom class="hub"/>
      <body name="rfproximal">
        <joint name="rfj3" class="flexion" range="-0.262 1.571"/>
        <geom class="phalanx" size="0.01 0.0225" pos="0 0 0.0225"/>
        <body name="rfmiddle" pos="0 0 0.045">
          <joint name="rfj2" class="flexion" range="0 1.571"/>
          <geom class="phalanx" size="0.0095 0.0125" pos="0 0 0.0125"/>
          <body name="rfdistal" pos="0 0 0.025">
            <joint name="rfj1" class="flexion" range="0 1.571"/>
            <geom class="phalanx" size="0.009 0.01" pos="0 0 0.01"/>
            <body name="rftip" pos="0 0 0.02">
              <geom name="rf_pad" class="pad"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- LF: knuckle on the palm's top edge at y = -0.0315 -->
    <body name="lfmetacarpal" pos="0 -0.021 -0.066">
      <joint name="lfj5" axis="0.5 0 0.8660254037844386" range="0 0.785"/>
      <geom type="box" size="0.008 0.01 0.03" pos="-0.011 -0.0105 0.036"/>
      <body name="lfknuckle" pos="0 -0.0105 0.066">
          <joint name="lfj4" class="abduction"/>
          <geom class="hub"/>
          <body name="lfproximal">
            <joint name="lfj3" class="flexion" range="-0.262 1.571"/>
            <geom class="phalanx" size="0.01 0.0225" pos="0 0 0.0225"/>
            <body name="lfmiddle" pos="0 0 0.045">
              <joint name="lfj2" class="flexion" range="0 1.571"/>
              <geom class="phalanx" size="0.0095 0.0125" pos="0 0 0.0125"/>
              <body name="lfdistal" pos="0 0 0.025">
                <joint name="lfj1" class="flexion" range="0 1.571"/>
                <geom class="phalanx" size="0.009 0.01" pos="0 0 0.01"/>
                <body name="lftip" pos="0 0 0.02">
                  <geom name="lf_pad" class="pad"/>
                </body>
              </body>
            </body>
          </body>
        </body>
    </body>
    <!-- TH: base at (0, 3.4, -8) cm, its z axis out of the palm (+x), its y axis along -y -->
    <body name="thbase" pos="0 0.034 -0.08" xyaxes="0 0 1 0 -1 0">
      <joint name="thj5" axis="1 0 0" range="-1.047 1.047"/>
      <geom class="hub"/>
      <body name="thproximal">
        <joint name="thj4" class="flexion" range="0 1.222"/>
        <joint name="thj3" axis="1 0 0" range="-0.209 0.209"/>
        <geom class="phalanx" size="0.011 0.019" pos="0 0 0.019"/>
        <body name="thmiddle" pos="0 0 0.038">
          <joint name="thj2" class="flexion" range="-0.524 0.524"/>
          <geom class="phalanx" size="0.0105 0.016" pos="0 0 0.016"/>
          <body name="thdistal" pos="0 0 0.032">
            <joint name="thj1" class="flexion" range="-0.262 1.571"/>
            <geom class="phalanx" size="0.01 0.011" pos="0 0 0.011"/>
            <body name="thtip" pos="0 0 0.022">
              <geom name="th_pad" class="pad"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
  </worldbody>
  <contact>
    <!-- the proximal phalanges stand on the palm's edge -->
    <exclude body1="palm" body2="ffproximal"/>
    <exclude body1="palm" body2="mfproximal"/>
    <exclude body1="palm" body2="rfproximal"/>
    <exclude body1="palm" body2="lfmetacarpal"/>
    <exclude body1="palm" body2="lfproximal"/>
    <exclude body1="palm" body2="thproximal"/>
  </contact>
  <equality>
    <!-- the distal joints follow the middle ones: j1 = j2 (Shadow's coupled j1/j2) -->
    <joint joint1="ffj1" joint2="ffj2" polycoef="0 1 0 0 0"/>
    <joint joint1="mfj1" joint2="mfj2" polycoef="0 1 0 0 0"/>
    <joint joint1="rfj1" joint2="rfj2" polycoef="0 1 0 0 0"/>
    <joint joint1="lfj1" joint2="lfj2" polycoef="0 1 0 0 0"/>
  </equality>
</mujoco>
